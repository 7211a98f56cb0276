#include "tasc/report/score_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/number_format.hpp"

namespace fs = std::filesystem;

namespace tasc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string> kPosteriorColumns = {"t_s",    "phase",     "grasped",
                                                    "argmax", "true_goal", "correct"};
const std::vector<std::string> kInferSummaryColumns = {
    "trace",         "graph",    "model",           "ticks",         "phase",
    "counted_ticks", "accuracy", "first_correct_s", "convergence_s", "argmax_switches"};
const std::vector<std::string> kAlignColumns = {
    "actor",     "target",       "action",        "n_constraints", "rstar_qw",      "rstar_qx",
    "rstar_qy",  "rstar_qz",     "eef_target_qw", "eef_target_qx", "eef_target_qy", "eef_target_qz",
    "angle_rad", "residual_max", "residuals",     "degenerate"};
const std::vector<std::string> kAlignOptional = {"aff_success", "aff_error_rad"};

// The names of a closed set (core/formats.hpp) a cell may hold; the empty name (no failure) is not
// one.
template <class E, std::size_t N>
std::set<std::string> name_set(const NameTable<E, N>& table) {
  std::set<std::string> out;
  for (const auto& entry : table)
    if (*entry.second != '\0') out.insert(entry.second);
  return out;
}
const std::set<std::string> kMethods = name_set(kMethodNames);
const std::set<std::string> kUserModels = name_set(kUserModelNames);
const std::set<std::string> kFailures = name_set(kTrialFailureNames);
const std::set<std::string> kPhases = name_set(kPhaseNames);

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// Exactly the `required` columns (any order), plus `optional` ones, plus those accepted by
// `extra` (posterior's p_<node>); each once.
template <class Extra>
void check_schema(const CsvTable& t, ScoreFileKind kind, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional, Extra extra) {
  const std::string what = std::string(to_string(kind));
  std::set<std::string> seen;
  for (const auto& h : t.header) {
    if (!seen.insert(h).second)
      throw InputError(t.source, "header", "column '" + h + "' appears twice");
    if (!contains(required, h) && !contains(optional, h) && !extra(h)) {
      throw InputError(t.source, "header", "unknown column '" + h + "' for " + what);
    }
  }
  for (const auto& r : required) {
    if (!seen.count(r))
      throw InputError(t.source, "header", "missing column '" + r + "' of " + what);
  }
}

bool no_extra(const std::string&) { return false; }

// Cell readers: every failure names the line and column.
struct Cells {
  const CsvTable& t;
  const CsvRecord& row;
  const std::string& text(const std::string& col) const { return row.fields[t.column(col)]; }
  [[noreturn]] void fail(const std::string& col, const std::string& problem) const {
    throw InputError(t.source, t.where(row, t.column(col)), problem);
  }
  std::string nonempty(const std::string& col) const {
    const std::string& s = text(col);
    if (s.empty()) fail(col, "must not be empty");
    return s;
  }
  double number(const std::string& col) const { return t.number(row, t.column(col)); }
  // Empty, or "nan" as infer writes an undefined time or accuracy: undefined (NaN).
  bool undefined(const std::string& col) const { return text(col).empty() || text(col) == "nan"; }
  double number_or_nan(const std::string& col) const { return undefined(col) ? kNaN : number(col); }
  double at_least(const std::string& col, double lo) const {
    const double v = number(col);
    if (v < lo)
      fail(col, "expected a number >= " + format_double(lo) + ", got '" + text(col) + "'");
    return v;
  }
  double in_unit(const std::string& col, bool allow_empty) const {
    if (allow_empty && text(col).empty()) return kNaN;
    const double v = number(col);
    if (v < 0.0 || v > 1.0) fail(col, "expected a number in [0, 1], got '" + text(col) + "'");
    return v;
  }
  long long integer(const std::string& col, long long lo) const {
    const auto v = parse_int(text(col));
    if (!v) fail(col, "expected an integer, got '" + text(col) + "'");
    if (*v < lo)
      fail(col, "expected an integer >= " + std::to_string(lo) + ", got '" + text(col) + "'");
    return *v;
  }
  bool flag(const std::string& col) const {
    const std::string& s = text(col);
    if (s == "1") return true;
    if (s == "0") return false;
    fail(col, "expected 0 or 1, got '" + s + "'");
  }
  std::string one_of(const std::string& col, const std::set<std::string>& allowed) const {
    const std::string& s = text(col);
    if (!allowed.count(s)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(col, "expected one of " + list + ", got '" + s + "'");
    }
    return s;
  }
};

// The optional count columns: all of a group or none (a partial group is a missing column).
void read_trial_counts(const Cells& c, TrialRow& r) {
  const auto group = [&](const std::vector<std::string>& cols) {
    std::size_t n = 0;
    for (const auto& col : cols) n += c.t.has_column(col) ? 1 : 0;
    if (n != 0 && n != cols.size())
      for (const auto& col : cols)
        if (!c.t.has_column(col))
          throw InputError(c.t.source, "header", "missing column '" + col + "' of trials");
    return n == cols.size();
  };
  const auto count = [&](const std::string& col, double most) {
    const double v = static_cast<double>(c.integer(col, 0));
    if (v > most) c.fail(col, "exceeds " + format_double(most));
    return v;
  };
  const double inputs = static_cast<double>(r.inputs),
               rotation = static_cast<double>(r.rotation_inputs);
  r.has_presses = group(kTrialsPressColumns);
  if (r.has_presses) {
    r.presses = count("presses", inputs);  // a press starts on a tick with input
    r.rotation_presses = count("rotation_presses", rotation);
  }
  r.has_phases = group(kTrialsPhaseColumns);
  if (r.has_phases) {
    r.time_to_grasp_s = c.number_or_nan("time_to_grasp_s");
    if (r.time_to_grasp_s < 0.0 || r.time_to_grasp_s > r.completion_time_s)
      c.fail("time_to_grasp_s",
             "expected a time in [0, completion_time_s], got '" + c.text("time_to_grasp_s") + "'");
    r.inputs_to_grasp = count("inputs_to_grasp", inputs);
    r.rotation_inputs_to_grasp = count("rotation_inputs_to_grasp", rotation);
    r.presses_to_grasp = count("presses_to_grasp", r.has_presses ? r.presses : inputs);
    r.rotation_presses_to_grasp =
        count("rotation_presses_to_grasp", r.has_presses ? r.rotation_presses : rotation);
  }
}

void read_trials(ScoreInputs& in, const CsvTable& t) {
  for (const auto& row : t.rows) {
    const Cells c{t, row};
    TrialRow r;
    r.task = c.nonempty("task");
    r.method = c.one_of("method", kMethods);
    r.scene = c.nonempty("scene");
    r.seed = c.integer("seed", std::numeric_limits<long long>::min());
    r.user_model = c.one_of("user_model", kUserModels);
    r.success = c.flag("success");
    r.failure = c.text("failure");
    if (r.success && !r.failure.empty())
      c.fail("failure", "must be empty for a successful trial, got '" + r.failure + "'");
    if (!r.success) c.one_of("failure", kFailures);
    r.completion_time_s = c.at_least("completion_time_s", 0.0);
    r.path_length_m = c.at_least("path_length_m", 0.0);
    r.inputs = c.integer("inputs", 0);
    r.rotation_inputs = c.integer("rotation_inputs", 0);
    if (r.rotation_inputs > r.inputs) {
      c.fail("rotation_inputs", "exceeds inputs (" + std::to_string(r.inputs) + ")");
    }
    r.assisted_fraction = c.in_unit("assisted_fraction", false);
    r.goal_accuracy = c.in_unit("goal_accuracy", true);
    read_trial_counts(c, r);
    r.source = t.source;
    r.line = row.line;
    in.trials.push_back(std::move(r));
  }
}

void read_relations(ScoreInputs& in, const CsvTable& t) {
  for (const auto& row : t.rows) {
    const Cells c{t, row};
    const std::string kind = c.one_of("kind", {"scene", "summary"});
    if (kind == "summary") {
      // Recomputed from the scene rows; only checked to be well-formed.
      for (const char* col : {"n_objects", "n_relations_kept", "rel_rr", "rel_success",
                              "aff_success", "aff_error_rad"})
        c.number(col);
      continue;
    }
    RelationRow r;
    r.dataset = c.text("dataset");
    r.scene = c.nonempty("scene");
    r.n_objects = c.integer("n_objects", 0);
    r.n_relations_kept = c.integer("n_relations_kept", 0);
    r.rel_rr = c.number("rel_rr");
    if (r.rel_rr > 1.0) c.fail("rel_rr", "expected a number <= 1, got '" + c.text("rel_rr") + "'");
    r.rel_success = c.flag("rel_success");
    r.aff_success = c.flag("aff_success");
    if (r.aff_success && !r.rel_success) c.fail("aff_success", "is 1 while rel_success is 0");
    r.aff_error_rad = c.at_least("aff_error_rad", 0.0);
    if (t.has_column("aff_success_implied")) {
      r.aff_success_implied = c.flag("aff_success_implied") ? 1 : 0;
      if (r.aff_success && r.aff_success_implied == 0)
        c.fail("aff_success_implied",
               "is 0 while aff_success is 1 (stated constraints that are right are implied too)");
    }
    r.missing = c.text("missing");
    r.source = t.source;
    r.line = row.line;
    in.relations.push_back(std::move(r));
  }
}

void read_posterior(ScoreInputs& in, const CsvTable& t) {
  PosteriorSeries s;
  s.source = t.source;
  s.label = fs::path(t.source).parent_path().filename().string();
  if (s.label.empty()) s.label = fs::path(t.source).stem().string();
  std::vector<std::size_t> pcols;
  for (std::size_t k = 0; k < t.header.size(); ++k) {
    if (t.header[k].rfind("p_", 0) == 0) {
      s.nodes.push_back(t.header[k].substr(2));
      pcols.push_back(k);
    }
  }
  if (s.nodes.empty()) throw InputError(t.source, "header", "no p_<node> column in posterior.csv");
  if (t.rows.empty()) throw InputError(t.source, "", "posterior.csv has no rows");
  for (const auto& row : t.rows) {
    const Cells c{t, row};
    const double time = c.number("t_s");
    if (!s.t_s.empty() && !(time > s.t_s.back())) c.fail("t_s", "time must increase strictly");
    s.t_s.push_back(time);
    s.phase.push_back(c.one_of("phase", kPhases));
    std::vector<double> p;
    double sum = 0.0;
    for (std::size_t k : pcols) {
      const double v = t.number(row, k);
      if (v < 0.0 || v > 1.0)
        throw InputError(t.source, t.where(row, k), "expected a probability in [0, 1]");
      p.push_back(v);
      sum += v;
    }
    if (std::fabs(sum - 1.0) > 1e-6) {
      throw InputError(t.source, "line " + std::to_string(row.line),
                       "the p_<node> columns sum to " + format_double(sum) + ", not 1");
    }
    s.p.push_back(std::move(p));
    s.argmax.push_back(c.text("argmax"));
    s.true_goal.push_back(c.text("true_goal"));
    s.correct.push_back(c.text("correct").empty() ? -1 : (c.flag("correct") ? 1 : 0));
  }
  in.posteriors.push_back(std::move(s));
}

void read_infer_summary(ScoreInputs& in, const CsvTable& t) {
  for (const auto& row : t.rows) {
    const Cells c{t, row};
    InferSummaryRow r;
    r.trace = c.text("trace");
    r.graph = c.text("graph");
    r.model = c.nonempty("model");
    r.phase = c.one_of("phase", kPhases);
    r.ticks = c.integer("ticks", 0);
    r.counted_ticks = c.integer("counted_ticks", 0);
    r.accuracy = c.undefined("accuracy") ? kNaN : c.in_unit("accuracy", false);
    r.first_correct_s = c.number_or_nan("first_correct_s");
    r.convergence_s = c.number_or_nan("convergence_s");
    r.argmax_switches = c.integer("argmax_switches", 0);
    r.source = t.source;
    r.line = row.line;
    in.infer_summaries.push_back(std::move(r));
  }
}

void read_align(ScoreInputs& in, const CsvTable& t) {
  const bool truth = t.has_column("aff_success");
  if (truth != t.has_column("aff_error_rad")) {
    throw InputError(t.source, "header", "aff_success and aff_error_rad come together");
  }
  for (const auto& row : t.rows) {
    const Cells c{t, row};
    AlignRow r;
    r.actor = c.nonempty("actor");
    r.target = c.nonempty("target");
    r.action = c.text("action");
    r.n_constraints = c.integer("n_constraints", 0);
    for (const char* col : {"rstar_qw", "rstar_qx", "rstar_qy", "rstar_qz", "eef_target_qw",
                            "eef_target_qx", "eef_target_qy", "eef_target_qz"})
      c.number(col);
    r.angle_rad = c.at_least("angle_rad", 0.0);
    r.residual_max = c.at_least("residual_max", 0.0);
    r.degenerate = c.flag("degenerate");
    if (truth) {
      r.aff_success = c.flag("aff_success") ? 1 : 0;
      r.aff_error_rad = c.at_least("aff_error_rad", 0.0);
    }
    r.source = t.source;
    r.line = row.line;
    in.aligns.push_back(std::move(r));
  }
}

bool wanted_in_folder(const fs::path& p) {
  if (p.extension() != ".csv") return false;
  const std::string name = p.filename().string();
  for (const char* prefix : {"relations", "trials", "posterior", "align"})
    if (name.rfind(prefix, 0) == 0) return true;
  return name == "summary.csv";
}

}  // namespace

const char* to_string(ScoreFileKind kind) {
  switch (kind) {
    case ScoreFileKind::kRelations:
      return "relations.csv";
    case ScoreFileKind::kTrials:
      return "trials.csv";
    case ScoreFileKind::kPosterior:
      return "posterior.csv";
    case ScoreFileKind::kInferSummary:
      return "summary.csv (infer)";
    case ScoreFileKind::kAlign:
      return "align.csv";
  }
  return "?";
}

ScoreFileKind classify_score_csv(const std::vector<std::string>& header,
                                 const std::string& source) {
  // One distinctive column per kind decides; check_schema then checks all of them.
  if (contains(header, "user_model")) return ScoreFileKind::kTrials;
  if (contains(header, "rel_rr")) return ScoreFileKind::kRelations;
  if (contains(header, "argmax") && contains(header, "t_s")) return ScoreFileKind::kPosterior;
  if (contains(header, "counted_ticks")) return ScoreFileKind::kInferSummary;
  if (contains(header, "rstar_qw")) return ScoreFileKind::kAlign;
  std::string first;
  for (std::size_t k = 0; k < header.size() && k < 4; ++k) first += (k ? "," : "") + header[k];
  throw InputError(source, "header",
                   "not the header of relations.csv, trials.csv, posterior.csv, summary.csv "
                   "(infer) or align.csv "
                   "(starts '" +
                       first + "')");
}

void add_score_csv(ScoreInputs& inputs, const std::string& text, const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  const ScoreFileKind kind = classify_score_csv(t.header, source);
  switch (kind) {
    case ScoreFileKind::kTrials:
      check_schema(
          t, kind, kTrialsColumns,
          [] {
            std::vector<std::string> o = kTrialsPressColumns;
            o.insert(o.end(), kTrialsPhaseColumns.begin(), kTrialsPhaseColumns.end());
            return o;
          }(),
          no_extra);
      read_trials(inputs, t);
      break;
    case ScoreFileKind::kRelations:
      check_schema(t, kind, kRelationsColumns, kRelationsOptionalColumns, no_extra);
      read_relations(inputs, t);
      break;
    case ScoreFileKind::kPosterior:
      check_schema(t, kind, kPosteriorColumns, {},
                   [](const std::string& h) { return h.rfind("p_", 0) == 0 && h.size() > 2; });
      read_posterior(inputs, t);
      break;
    case ScoreFileKind::kInferSummary:
      check_schema(t, kind, kInferSummaryColumns, {}, no_extra);
      read_infer_summary(inputs, t);
      break;
    case ScoreFileKind::kAlign:
      check_schema(t, kind, kAlignColumns, kAlignOptional, no_extra);
      read_align(inputs, t);
      break;
  }
  inputs.files.push_back({source, kind, t.rows.size()});
}

void check_score_duplicates(const ScoreInputs& inputs) {
  std::map<std::tuple<std::string, std::string, std::string, long long, std::string>,
           const TrialRow*>
      trials;
  for (const auto& r : inputs.trials) {
    const auto [it, fresh] =
        trials.emplace(std::make_tuple(r.task, r.method, r.scene, r.seed, r.user_model), &r);
    if (!fresh) {
      const TrialRow& o = *it->second;
      throw InputError(r.source, "line " + std::to_string(r.line),
                       "trial (task " + r.task + ", method " + r.method + ", scene " + r.scene +
                           ", seed " + std::to_string(r.seed) + ", user_model " + r.user_model +
                           ") already in " + o.source + " line " + std::to_string(o.line) +
                           " (shards must hold disjoint trials)");
    }
  }
  std::map<std::pair<std::string, std::string>, const RelationRow*> scenes;
  for (const auto& r : inputs.relations) {
    const auto [it, fresh] = scenes.emplace(std::make_pair(r.dataset, r.scene), &r);
    if (!fresh) {
      throw InputError(r.source, "line " + std::to_string(r.line),
                       "scene " + r.scene + " of dataset '" + r.dataset + "' already in " +
                           it->second->source + " line " + std::to_string(it->second->line));
    }
  }
}

std::vector<fs::path> collect_score_files(const std::vector<fs::path>& paths) {
  std::vector<fs::path> files;
  std::set<fs::path> seen;
  auto add = [&](const fs::path& p) {
    std::error_code ec;
    fs::path canon = fs::weakly_canonical(p, ec);
    if (ec) canon = p;
    if (!seen.insert(canon).second)
      throw InputError(p.string(), "", "given twice (directly or inside a folder)");
    files.push_back(p);
  };
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> found;
      for (fs::recursive_directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec)) {
        if (it->is_regular_file(ec) && wanted_in_folder(it->path())) found.push_back(it->path());
      }
      if (ec) throw InputError(p.string(), "", "cannot list the folder: " + ec.message());
      std::sort(found.begin(), found.end());
      if (found.empty()) {
        throw InputError(p.string(), "",
                         "no relations*.csv, trials*.csv, posterior*.csv, summary.csv or "
                         "align*.csv in the folder");
      }
      for (const auto& f : found) add(f);
    } else if (fs::exists(p, ec)) {
      add(p);
    } else {
      throw InputError(p.string(), "", "no such file or folder");
    }
  }
  return files;
}

ScoreInputs read_score_inputs(const std::vector<fs::path>& files) {
  ScoreInputs in;
  for (const auto& f : files) add_score_csv(in, read_text_file(f), f.string());
  check_score_duplicates(in);
  return in;
}

}  // namespace tasc
