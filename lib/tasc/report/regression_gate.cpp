#include "tasc/report/regression_gate.hpp"

#include <fnmatch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string yaml_where(const YAML::Mark& m) {
  if (m.line < 0) return "";
  return "line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1);
}

double non_negative(const YAML::Node& n, const std::string& source, const std::string& field) {
  std::optional<double> v;
  if (n.IsScalar()) v = parse_double(n.Scalar());
  if (!v || *v < 0.0)
    throw InputError(source, field + " (" + yaml_where(n.Mark()) + ")", "expected a number >= 0");
  return *v;
}
}  // namespace

const char* to_string(GateDirection d) {
  switch (d) {
    case GateDirection::kHigher:
      return "higher";
    case GateDirection::kLower:
      return "lower";
    case GateDirection::kBoth:
      return "both";
  }
  return "?";
}

const char* to_string(GateVerdict v) {
  switch (v) {
    case GateVerdict::kUnchanged:
      return "unchanged";
    case GateVerdict::kBetter:
      return "better";
    case GateVerdict::kWorseWithin:
      return "worse, within tolerance";
    case GateVerdict::kChangedWithin:
      return "changed, within tolerance";
    case GateVerdict::kRegressed:
      return "REGRESSED";
    case GateVerdict::kChanged:
      return "CHANGED";
    case GateVerdict::kMissing:
      return "MISSING (regression)";
    case GateVerdict::kNew:
      return "new (not gated)";
  }
  return "?";
}

const ToleranceRule* Tolerances::find(const std::string& metric) const {
  for (const auto& r : rules)
    if (::fnmatch(r.pattern.c_str(), metric.c_str(), 0) == 0) return &r;
  return nullptr;
}

Tolerances parse_tolerances_yaml(const std::string& text, const std::string& source) {
  Tolerances t;
  t.source = source;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, yaml_where(e.mark), "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(source, "", "expected a mapping with the key 'rules'");
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key != "rules")
      throw InputError(source, key + " (" + yaml_where(kv.first.Mark()) + ")",
                       "unknown key (expected 'rules')");
  }
  const YAML::Node rules = root["rules"];
  if (!rules || !rules.IsSequence() || rules.size() == 0) {
    throw InputError(source, "rules", "expected a non-empty list of {metric, direction, abs, rel}");
  }
  for (std::size_t i = 0; i < rules.size(); ++i) {
    const YAML::Node r = rules[i];
    const std::string field = "rules[" + std::to_string(i) + "]";
    if (!r.IsMap())
      throw InputError(source, field + " (" + yaml_where(r.Mark()) + ")", "expected a mapping");
    ToleranceRule rule;
    bool have_metric = false, have_direction = false;
    for (const auto& kv : r) {
      const std::string key = kv.first.Scalar();
      const std::string f = field + "." + key;
      if (key == "metric") {
        if (!kv.second.IsScalar() || kv.second.Scalar().empty())
          throw InputError(source, f, "expected a glob pattern");
        rule.pattern = kv.second.Scalar();
        have_metric = true;
      } else if (key == "direction") {
        const std::string d = kv.second.IsScalar() ? kv.second.Scalar() : "";
        if (d == "higher")
          rule.direction = GateDirection::kHigher;
        else if (d == "lower")
          rule.direction = GateDirection::kLower;
        else if (d == "both")
          rule.direction = GateDirection::kBoth;
        else
          throw InputError(source, f + " (" + yaml_where(kv.second.Mark()) + ")",
                           "expected higher, lower or both, got '" + d + "'");
        have_direction = true;
      } else if (key == "abs") {
        rule.abs = non_negative(kv.second, source, f);
      } else if (key == "rel") {
        rule.rel = non_negative(kv.second, source, f);
      } else {
        throw InputError(source, f + " (" + yaml_where(kv.first.Mark()) + ")",
                         "unknown key (expected metric, direction, abs, rel)");
      }
    }
    if (!have_metric) throw InputError(source, field, "missing 'metric'");
    if (!have_direction) throw InputError(source, field, "missing 'direction'");
    t.rules.push_back(rule);
  }
  return t;
}

Tolerances read_tolerances(const std::filesystem::path& path) {
  return parse_tolerances_yaml(read_text_file(path), path.string());
}

std::map<std::string, double> parse_baseline_csv(const std::string& text,
                                                 const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  if (t.header != std::vector<std::string>{"metric", "value"}) {
    throw InputError(source, "header", "expected 'metric,value'");
  }
  std::map<std::string, double> m;
  for (const auto& row : t.rows) {
    const std::string& key = row.fields[0];
    if (key.empty()) throw InputError(source, t.where(row, 0), "must not be empty");
    const double v = t.number(row, 1);
    if (!m.emplace(key, v).second)
      throw InputError(source, t.where(row, 0), "metric '" + key + "' appears twice");
  }
  return m;
}

std::map<std::string, double> read_baseline_csv(const std::filesystem::path& path) {
  return parse_baseline_csv(read_text_file(path), path.string());
}

std::string baseline_csv_text(const std::map<std::string, double>& metrics) {
  std::ostringstream out;
  CsvWriter csv(out, {"metric", "value"});
  for (const auto& [k, v] : metrics) csv.cell(k).cell(v).end_row();
  return out.str();
}

GateResult evaluate_gate(const std::map<std::string, double>& baseline,
                         const std::map<std::string, double>& metrics, const Tolerances& tolerances,
                         const std::string& baseline_source) {
  GateResult res;
  for (const auto& [key, base] : baseline) {
    const ToleranceRule* rule = tolerances.find(key);
    if (!rule) {
      throw InputError(tolerances.source, "rules",
                       "no rule matches metric '" + key + "' of " + baseline_source +
                           " (add one, e.g. a last rule for '*')");
    }
    GateRow row;
    row.metric = key;
    row.baseline = base;
    row.direction = rule->direction;
    row.allowed = std::max(rule->abs, rule->rel * std::fabs(base));
    std::string tol;
    if (rule->abs > 0.0 || rule->rel == 0.0) tol = "abs " + format_double(rule->abs);
    if (rule->rel > 0.0)
      tol +=
          (tol.empty() ? "" : ", ") + std::string("rel ") + format_double(100.0 * rule->rel) + " %";
    row.tolerance = tol;
    const auto it = metrics.find(key);
    if (it == metrics.end()) {
      row.value = kNaN;
      row.verdict = GateVerdict::kMissing;
      ++res.missing;
      res.rows.push_back(row);
      continue;
    }
    row.value = it->second;
    const double change = row.value - base;
    const double slop = 1e-12 * std::max(1.0, std::fabs(base));
    // "worse": how far the value moved in the bad direction (negative when it improved).
    double worse = 0.0;
    switch (rule->direction) {
      case GateDirection::kHigher:
        worse = -change;
        break;
      case GateDirection::kLower:
        worse = change;
        break;
      case GateDirection::kBoth:
        worse = std::fabs(change);
        break;
    }
    if (worse > row.allowed + slop && rule->direction == GateDirection::kBoth) {
      // No direction is meant (a baseline method's metrics): moving either way is a change.
      row.verdict = GateVerdict::kChanged;
      ++res.changed;
    } else if (worse > row.allowed + slop) {
      row.verdict = GateVerdict::kRegressed;
      ++res.regressed;
    } else if (std::fabs(change) <= slop) {
      row.verdict = GateVerdict::kUnchanged;
    } else if (rule->direction == GateDirection::kBoth) {
      row.verdict = GateVerdict::kChangedWithin;
    } else {
      row.verdict = worse > 0.0 ? GateVerdict::kWorseWithin : GateVerdict::kBetter;
    }
    res.rows.push_back(row);
  }
  for (const auto& [key, v] : metrics) {
    if (baseline.count(key)) continue;
    GateRow row;
    row.metric = key;
    row.baseline = kNaN;
    row.value = v;
    row.verdict = GateVerdict::kNew;
    const ToleranceRule* rule = tolerances.find(key);
    if (rule) row.direction = rule->direction;
    res.rows.push_back(row);
  }
  return res;
}

namespace {
// Six significant digits on the terminal; gate.csv keeps the exact values.
std::string show(double v, bool sign = false) {
  if (std::isnan(v)) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, sign ? "%+.6g" : "%.6g", v);
  return buf;
}
const char* direction_label(GateDirection d) {
  switch (d) {
    case GateDirection::kHigher:
      return "higher is better";
    case GateDirection::kLower:
      return "lower is better";
    case GateDirection::kBoth:
      return "must not move";
  }
  return "?";
}
}  // namespace

std::string format_gate_table(const GateResult& r) {
  std::vector<std::vector<std::string>> cells;
  cells.push_back({"metric", "baseline", "new", "change", "tolerance", "direction", "verdict"});
  std::size_t unchanged = 0, gated = 0;
  for (const auto& row : r.rows) {
    gated += row.verdict != GateVerdict::kNew;
    if (row.verdict == GateVerdict::kUnchanged) {
      ++unchanged;
      continue;  // only what moved (gate.csv lists every metric)
    }
    std::string tol = "-";
    if (row.verdict != GateVerdict::kNew) tol = row.tolerance + " (" + show(row.allowed) + ")";
    cells.push_back({row.metric, show(row.baseline), show(row.value),
                     show(row.value - row.baseline, true), tol, direction_label(row.direction),
                     to_string(row.verdict)});
  }
  std::ostringstream out;
  if (cells.size() == 1) {
    out << "gate: no metric moved\n";
  } else {
    std::vector<std::size_t> width(cells.front().size(), 0);
    for (const auto& row : cells)
      for (std::size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], row[k].size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      for (std::size_t k = 0; k < cells[i].size(); ++k) {
        out << cells[i][k];
        if (k + 1 < cells[i].size()) out << std::string(width[k] - cells[i][k].size() + 2, ' ');
      }
      out << '\n';
      if (i == 0) {
        for (std::size_t k = 0; k < width.size(); ++k)
          out << std::string(width[k], '-') << (k + 1 < width.size() ? "  " : "");
        out << '\n';
      }
    }
  }
  out << "gate: " << gated << " metrics against the baseline (" << unchanged
      << " unchanged, not listed), " << r.regressed << " regressed, " << r.changed << " changed, "
      << r.missing << " missing -> " << (r.passed() ? "PASS" : "FAIL") << '\n';
  return out.str();
}

void write_gate_csv(std::ostream& out, const GateResult& r) {
  CsvWriter csv(out, {"metric", "baseline", "new", "allowed", "tolerance", "direction", "verdict"});
  for (const auto& row : r.rows) {
    csv.cell(row.metric);
    if (std::isnan(row.baseline))
      csv.cell("");
    else
      csv.cell(row.baseline);
    if (std::isnan(row.value))
      csv.cell("");
    else
      csv.cell(row.value);
    csv.cell(row.allowed)
        .cell(row.tolerance)
        .cell(to_string(row.direction))
        .cell(to_string(row.verdict))
        .end_row();
  }
}

}  // namespace tasc
