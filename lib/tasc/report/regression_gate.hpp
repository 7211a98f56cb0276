#pragma once
// The metric regression gate (docs/report.md "Regression gate"): the metrics of this run against
// a committed baseline (reports/baseline/<name>.csv, long format `metric,value`), with
// per-metric tolerances and directions from a YAML file (configs/regression.yaml).
//
// A metric regressed when it moved in its bad direction by more than
// allowed = max(abs, rel * |baseline|) (plus 1e-12 * max(1, |baseline|) so that round-off on an
// unchanged value never fails the gate); a baseline metric missing from this run is a
// regression too. Metrics only in this run are listed as new and never fail.
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace tasc {

enum class GateDirection { kHigher, kLower, kBoth };  // which way is better; kBoth: any move is bad
const char* to_string(GateDirection d);

struct ToleranceRule {
  std::string pattern;  // fnmatch(3) glob over the metric key; '*' also matches '/'
  GateDirection direction = GateDirection::kHigher;
  double abs = 0.0;  // allowed move in the bad direction, in the metric's unit
  double rel = 0.0;  // ... as a fraction of |baseline|
};

struct Tolerances {
  std::string source;
  std::vector<ToleranceRule> rules;  // the first rule whose pattern matches decides
  // The first matching rule, or nullptr.
  const ToleranceRule* find(const std::string& metric) const;
};

// YAML: `rules:` a list of {metric: <glob>, direction: higher|lower|both, abs: x, rel: y}.
// InputError(source, "line N, column M" or "rules[i].key", problem) on anything else.
Tolerances parse_tolerances_yaml(const std::string& text, const std::string& source);
Tolerances read_tolerances(const std::filesystem::path& path);

// Baseline CSV: header `metric,value`, unique non-empty keys, finite values.
std::map<std::string, double> parse_baseline_csv(const std::string& text,
                                                 const std::string& source);
std::map<std::string, double> read_baseline_csv(const std::filesystem::path& path);
std::string baseline_csv_text(const std::map<std::string, double>& metrics);  // sorted by key

// kRegressed: moved the bad way beyond tolerance (directional rules); kChanged: moved either way
// beyond tolerance under a `both` rule (baseline methods, where no direction is meant). Both fail.
enum class GateVerdict {
  kUnchanged,
  kBetter,
  kWorseWithin,
  kChangedWithin,
  kRegressed,
  kChanged,
  kMissing,
  kNew
};
const char* to_string(GateVerdict v);

struct GateRow {
  std::string metric;
  double baseline = 0.0;  // NaN for kNew
  double value = 0.0;     // NaN for kMissing
  double allowed = 0.0;   // max(abs, rel |baseline|)
  std::string tolerance;  // as configured, e.g. "abs 0.05" or "rel 10 %"
  GateDirection direction = GateDirection::kHigher;
  GateVerdict verdict = GateVerdict::kUnchanged;
};

struct GateResult {
  std::vector<GateRow> rows;  // baseline metrics in key order, then the new ones
  std::size_t regressed = 0, changed = 0, missing = 0;
  bool passed() const { return regressed == 0 && changed == 0 && missing == 0; }
};

// InputError(tolerances.source, "rules", ...) when a baseline metric matches no rule.
GateResult evaluate_gate(const std::map<std::string, double>& baseline,
                         const std::map<std::string, double>& metrics, const Tolerances& tolerances,
                         const std::string& baseline_source);

// A fixed-width text table for a terminal of the metrics that moved, were missing or are new
// (metric, baseline, new, change, tolerance (allowed move), direction, verdict; 6 significant
// digits) and a last line with the totals and PASS / FAIL.
std::string format_gate_table(const GateResult& result);
void write_gate_csv(std::ostream& out, const GateResult& result);

}  // namespace tasc
