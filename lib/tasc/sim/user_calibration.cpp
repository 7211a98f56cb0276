#include "tasc/sim/user_calibration.hpp"

#include <nlopt.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {
namespace fs = std::filesystem;

const char* to_string(CalibrationMetric m) {
  switch (m) {
    case CalibrationMetric::kCompletionTime:
      return "completion_time_s";
    case CalibrationMetric::kPathLength:
      return "path_length_m";
    case CalibrationMetric::kInputs:
      return "inputs";
    case CalibrationMetric::kSuccess:
      return "success_rate";
    case CalibrationMetric::kSuccessTime:
      return "success_time_s";
  }
  return "completion_time_s";
}

const std::vector<CalibrationMetric>& calibration_metrics() {
  static const std::vector<CalibrationMetric> all = {
      CalibrationMetric::kCompletionTime, CalibrationMetric::kPathLength,
      CalibrationMetric::kInputs, CalibrationMetric::kSuccess, CalibrationMetric::kSuccessTime};
  return all;
}

std::vector<CalibrationTarget> read_calibration_targets(const fs::path& file) {
  std::ifstream probe(file);
  if (!probe)
    throw InputError(file.string(), "file", "cannot read the targets (missing or unreadable)");
  std::ostringstream text;
  for (std::string line; std::getline(probe, line);)
    text << (line.rfind('#', 0) == 0 ? "" : line) << "\n";
  const CsvTable t = parse_csv(text.str(), file.string());
  const std::size_t task_col = t.column("task");
  std::vector<CalibrationTarget> out;
  for (const CsvRecord& rec : t.rows) {
    CalibrationTarget target;
    target.task = rec.fields[task_col];
    if (target.task.empty()) throw InputError(file.string(), t.where(rec, task_col), "empty task");
    bool any = false;
    for (CalibrationMetric m : calibration_metrics()) {
      if (!t.has_column(to_string(m))) {
        if (m != CalibrationMetric::kSuccess && m != CalibrationMetric::kSuccessTime)
          t.column(to_string(m));  // throws: missing column
        continue;
      }
      const std::size_t c = t.column(to_string(m));
      if (rec.fields[c].empty()) continue;
      const double v = t.number(rec, c);
      const bool ok = m == CalibrationMetric::kSuccess ? (v >= 0.0 && v <= 1.0) : v > 0.0;
      if (!ok)
        throw InputError(file.string(), t.where(rec, c),
                         m == CalibrationMetric::kSuccess ? "expected a rate in [0, 1]"
                                                          : "expected a positive mean");
      target.value[static_cast<int>(m)] = v;
      any = true;
    }
    if (!any)
      throw InputError(file.string(), "line " + std::to_string(rec.line),
                       "no target value for task " + target.task);
    for (const CalibrationTarget& o : out)
      if (o.task == target.task)
        throw InputError(file.string(), t.where(rec, task_col),
                         "task " + target.task + " appears twice");
    out.push_back(target);
  }
  if (out.empty()) throw InputError(file.string(), "rows", "no targets");
  return out;
}

namespace {

bool is_motion_key(const std::string& e) { return e.rfind("key_", 0) == 0 && e != "key_gripper"; }
bool is_rotation_key(const std::string& e) {
  return e.rfind("key_roll", 0) == 0 || e.rfind("key_pitch", 0) == 0 || e.rfind("key_yaw", 0) == 0;
}
// The single motion key of a tick, "" for none or several.
std::string single_key(const TraceTick& t) {
  std::string key;
  for (const std::string& e : t.events)
    if (is_motion_key(e)) {
      if (!key.empty()) return "";
      key = e;
    }
  return key;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Pools per-trace observations, then reduces them.
struct TraceObservations {
  std::vector<double> dts, steps, turns;
  std::vector<std::size_t> holds, gaps;
  std::size_t input_ticks = 0, ticks = 0, trials = 0;

  void add(const Trace& tr) {
    const auto& k = tr.ticks;
    ++trials;
    ticks += k.size();
    for (std::size_t i = 0; i + 1 < k.size(); ++i) {
      dts.push_back(k[i + 1].t_s - k[i].t_s);
      const std::string key = single_key(k[i]);
      if (key.empty()) continue;
      if (is_rotation_key(key))
        turns.push_back(geodesic_angle(k[i + 1].eef_q_world.toRotationMatrix(),
                                       k[i].eef_q_world.toRotationMatrix()));
      else
        steps.push_back((k[i + 1].eef_p_world - k[i].eef_p_world).norm());
    }
    // Runs of one held key, and idle gaps between inputs.
    std::size_t run = 0, gap = 0;
    std::string run_key;
    bool seen_input = false;
    for (const TraceTick& t : k) {
      const bool input = t.has_user_input();
      input_ticks += input ? 1 : 0;
      const std::string key = single_key(t);
      if (!key.empty() && key == run_key) {
        ++run;
      } else {
        if (run >= 2) holds.push_back(run);
        run = key.empty() ? 0 : 1;
        run_key = key;
      }
      if (input) {
        if (seen_input && gap > 0) gaps.push_back(gap);
        gap = 0;
        seen_input = true;
      } else if (seen_input) {
        ++gap;
      }
    }
    if (run >= 2) holds.push_back(run);
  }

  TraceStatistics reduce() const {
    TraceStatistics s;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.dt_s = median(dts);
    s.key_translation_step_m = median(steps);
    s.key_rotation_step_rad = median(turns);
    s.holds = holds.size();
    s.hold_mean_s = nan;
    if (!holds.empty()) {
      double sum = 0.0;
      for (std::size_t h : holds) sum += static_cast<double>(h);
      s.hold_mean_s = sum / static_cast<double>(holds.size()) * s.dt_s;
    }
    s.gaps = gaps.size();
    s.reaction_time_s = s.think_pause_mean_s = s.think_pause_probability = nan;
    if (!gaps.empty()) {
      std::map<std::size_t, std::size_t> count;
      for (std::size_t g : gaps) ++count[g];
      std::size_t mode = count.begin()->first;
      for (const auto& [g, c] : count)
        if (c > count[mode]) mode = g;
      s.reaction_time_s = static_cast<double>(mode) * s.dt_s;
      double sum = 0.0;
      for (std::size_t g : gaps)
        if (g > mode + 2) {
          sum += static_cast<double>(g);
          ++s.long_gaps;
        }
      if (s.long_gaps > 0) s.think_pause_mean_s = sum / static_cast<double>(s.long_gaps) * s.dt_s;
      // A gap is the wait after a released hold or tap: a think pause with the probability, or
      // made one by the pause at a sub-goal (three per trial: pre-grasp, grasp, above the goal).
      constexpr double kSubgoalsPerTrial = 3.0;
      const double subgoals = std::min(kSubgoalsPerTrial * static_cast<double>(trials),
                                       0.5 * static_cast<double>(s.long_gaps));
      s.think_pause_probability =
          (static_cast<double>(s.long_gaps) - subgoals) / (static_cast<double>(s.gaps) - subgoals);
    }
    s.input_rate_hz =
        ticks ? static_cast<double>(input_ticks) / (static_cast<double>(ticks) * s.dt_s) : nan;
    return s;
  }
};

}  // namespace

TraceTargets targets_from_traces(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw InputError(folder.string(), "folder", "not a folder of trace CSVs");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(folder.string(), "files", "no trace CSV in the folder");
  struct Sums {
    double time = 0.0, path = 0.0, inputs = 0.0;
    std::size_t n = 0;
  };
  std::map<std::string, Sums> by_task;
  TraceObservations obs;
  for (const fs::path& f : files) {
    const std::string stem = f.stem().string();
    const auto a = stem.find("__");
    const auto b = a == std::string::npos ? a : stem.find("__", a + 2);
    if (b == std::string::npos)
      throw InputError(
          f.string(), "file name",
          "expected replay's trace name <task>__<method>__<scene>__<seed>__<user>.csv");
    std::string task = stem.substr(0, a), method = stem.substr(a + 2, b - a - 2);
    std::replace(task.begin(), task.end(), '_', '-');
    const Trace tr = read_trace_csv(f);
    bool assisted = method_from_string(method) != MethodId::kTeleop;
    if (tr.has_mode)
      for (const TraceTick& t : tr.ticks)
        assisted = assisted || assist_mode_from_string(t.mode) != AssistMode::kTeleop || t.assisted;
    if (assisted)
      throw InputError(
          f.string(), "method",
          "an assisted trial: users are calibrated on unassisted (teleop) trials only");
    if (tr.ticks.size() < 2)
      throw InputError(f.string(), "rows", "a trace needs at least two ticks");
    obs.add(tr);
    const TraceStats st = trace_stats(tr);
    const double dt = tr.ticks[1].t_s - tr.ticks[0].t_s;
    Sums& s = by_task[task];
    s.time += static_cast<double>(tr.ticks.size()) * dt;  // as trials.csv counts it: ticks / rate
    s.path += st.path_length_m;
    s.inputs += static_cast<double>(st.inputs);
    ++s.n;
  }
  TraceTargets out;
  out.files = files.size();
  out.statistics = obs.reduce();
  for (const auto& [task, s] : by_task) {
    CalibrationTarget t;
    t.task = task;
    t.trials = s.n;
    const double n = static_cast<double>(s.n);
    t.value[static_cast<int>(CalibrationMetric::kCompletionTime)] = s.time / n;
    t.value[static_cast<int>(CalibrationMetric::kPathLength)] = s.path / n;
    t.value[static_cast<int>(CalibrationMetric::kInputs)] = s.inputs / n;
    out.targets.push_back(t);
  }
  return out;
}

std::vector<std::string> apply_trace_statistics(const TraceStatistics& s, UserOptions& user) {
  std::vector<std::string> set;
  const auto apply = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) return;
    set_user_parameter(user, *find_user_parameter(name), v, "trace statistics");
    set.emplace_back(name);
  };
  apply("key_translation_step_m", s.key_translation_step_m);
  apply("key_rotation_step_rad", s.key_rotation_step_rad);
  apply("hold_mean_s", s.hold_mean_s);
  apply("reaction_time_s", s.reaction_time_s);
  apply("think_pause_mean_s", s.think_pause_mean_s);
  apply("think_pause_probability", s.think_pause_probability);
  return set;
}

FittedParameter parse_fit_parameter(const std::string& text, const UserOptions& start) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string p; std::getline(in, p, ':');) parts.push_back(p);
  if (parts.empty() || (parts.size() != 1 && parts.size() != 3))
    throw UsageError("--fit", "expected name or name:lo:hi; got '" + text + "'");
  const UserParameter* p = find_user_parameter(parts[0]);
  if (!p || !p->real)
    throw UsageError("--fit",
                     "'" + parts[0] + "' is not a real-valued user parameter (docs/replay.md)");
  FittedParameter f;
  f.name = p->name;
  f.lower = p->min;
  f.upper = p->max;
  if (parts.size() == 3) {
    const std::optional<double> lo = parse_double(parts[1]), hi = parse_double(parts[2]);
    if (!lo || !hi) throw UsageError("--fit", "bounds of '" + text + "' are not numbers");
    f.lower = *lo;
    f.upper = *hi;
  }
  const bool lo_bad = p->min_exclusive ? !(f.lower > p->min) : !(f.lower >= p->min);
  if (lo_bad || !(f.upper <= p->max) || !(f.lower < f.upper))
    throw UsageError("--fit", "bounds of '" + text +
                                  "' must satisfy lo < hi inside the parameter's range " +
                                  (p->min_exclusive ? "(" : "[") + format_double(p->min) + ", " +
                                  format_double(p->max) + "]");
  f.start = std::clamp(start.*p->real, f.lower, f.upper);
  f.value = f.start;
  return f;
}

namespace {

// One evaluation: every target task's teleop users with the same seeds, means per task.
struct Evaluator {
  const std::vector<const ReplayScene*>& scenes;
  const std::vector<CalibrationTarget>& targets;
  const ReplayOptions& base;
  const CalibrationOptions& options;
  std::vector<TrialSpec> plan;
  std::map<std::string, const ReplayScene*> by_id;

  Evaluator(const std::vector<const ReplayScene*>& s, const std::vector<CalibrationTarget>& t,
            const ReplayOptions& b, const CalibrationOptions& o)
      : scenes(s), targets(t), base(b), options(o) {
    StudySpec spec;
    for (const CalibrationTarget& x : targets) spec.tasks.push_back(x.task);
    spec.methods = {MethodId::kTeleop};  // unassisted only, by construction
    spec.users = options.users;
    spec.seed = options.seed;
    std::vector<std::string> present;
    for (const ReplayScene* sc : scenes) present.push_back(sc->truth.task);
    for (const std::string& task : spec.tasks)
      if (std::find(present.begin(), present.end(), task) == present.end())
        throw UsageError("--targets", "no scene of the dataset has task '" + task + "'");
    plan = plan_study(scenes, spec);
    for (const ReplayScene* sc : scenes) by_id[sc->id] = sc;
  }

  // Per target, per metric: the simulated mean.
  using Means = std::array<double, kCalibrationMetricCount>;
  std::vector<Means> means(const UserOptions& user) const {
    ReplayOptions ro = base;
    ro.user = user;
    std::vector<TrialResult> results(plan.size());
    parallel_for(plan.size(), options.threads, [&](std::size_t i) {
      results[i] = run_closed_loop_trial(*by_id.at(plan[i].scene), plan[i], ro, false);
    });
    std::vector<Means> out;
    const auto at = [](CalibrationMetric m) { return static_cast<std::size_t>(m); };
    for (const CalibrationTarget& t : targets) {
      Means sum{};
      double n = 0.0, successes = 0.0;
      for (const TrialResult& r : results) {  // plan order: deterministic sums
        if (r.spec.task != t.task) continue;
        sum[at(CalibrationMetric::kCompletionTime)] += r.completion_time_s;
        sum[at(CalibrationMetric::kPathLength)] += r.path_length_m;
        sum[at(CalibrationMetric::kInputs)] += static_cast<double>(r.inputs);
        if (r.success) {
          successes += 1.0;
          sum[at(CalibrationMetric::kSuccessTime)] += r.completion_time_s;
        }
        n += 1.0;
      }
      for (CalibrationMetric m : {CalibrationMetric::kCompletionTime,
                                  CalibrationMetric::kPathLength, CalibrationMetric::kInputs})
        sum[at(m)] /= n;
      sum[at(CalibrationMetric::kSuccess)] = successes / n;
      sum[at(CalibrationMetric::kSuccessTime)] =
          successes > 0.0 ? sum[at(CalibrationMetric::kSuccessTime)] / successes : base.timeout_s;
      out.push_back(sum);
    }
    return out;
  }

  static double residual(CalibrationMetric m, double fitted, double target) {
    return m == CalibrationMetric::kSuccess ? fitted - target : (fitted - target) / target;
  }
  double cost(const std::vector<Means>& m) const {
    double c = 0.0;
    for (std::size_t i = 0; i < targets.size(); ++i)
      for (CalibrationMetric k : calibration_metrics()) {
        const auto& v = targets[i].value[static_cast<int>(k)];
        if (v) c += std::pow(residual(k, m[i][static_cast<int>(k)], *v), 2);
      }
    return c;
  }
};

struct NloptState {
  const Evaluator* eval;
  const UserOptions* start;
  const std::vector<FittedParameter>* params;
  const CalibrationProgress* progress;
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
};

UserOptions with_unit_values(const UserOptions& start, const std::vector<FittedParameter>& params,
                             const double* x) {
  UserOptions u = start;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const FittedParameter& p = params[i];
    u.*find_user_parameter(p.name)->real =
        p.lower + std::clamp(x[i], 0.0, 1.0) * (p.upper - p.lower);
  }
  return u;
}

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free
  auto* s = static_cast<NloptState*>(data);
  const double c = s->eval->cost(s->eval->means(with_unit_values(*s->start, *s->params, x)));
  ++s->evaluations;
  s->best = std::min(s->best, c);
  if (*s->progress) (*s->progress)(s->evaluations, c, s->best);
  return c;
}

const char* nlopt_reason(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "success";
    case NLOPT_STOPVAL_REACHED:
      return "objective below the stop value";
    case NLOPT_FTOL_REACHED:
      return "objective change below tolerance";
    case NLOPT_XTOL_REACHED:
      return "parameter change below tolerance";
    case NLOPT_MAXEVAL_REACHED:
      return "evaluation budget used";
    case NLOPT_MAXTIME_REACHED:
      return "time budget used";
    case NLOPT_ROUNDOFF_LIMITED:
      return "round-off limited";
    case NLOPT_FORCED_STOP:
      return "forced stop";
    default:
      return "failed";
  }
}

}  // namespace

CalibrationResult calibrate_user(const std::vector<const ReplayScene*>& scenes,
                                 const std::vector<CalibrationTarget>& targets,
                                 const UserOptions& start, const ReplayOptions& base,
                                 const CalibrationOptions& options,
                                 const CalibrationProgress& progress) {
  start.validate();
  const Evaluator eval(scenes, targets, base, options);
  CalibrationResult r;
  r.parameters = options.parameters;
  r.trials_per_evaluation = eval.plan.size();
  const auto start_means = eval.means(start);
  r.start_cost = eval.cost(start_means);
  r.fitted = start;
  r.cost = r.start_cost;
  r.stop_reason = "nothing to fit";
  r.evaluations = 1;
  if (!options.parameters.empty()) {
    const unsigned n = static_cast<unsigned>(options.parameters.size());
    nlopt_opt opt = nlopt_create(NLOPT_LN_SBPLX, n);
    std::vector<double> lo(n, 0.0), hi(n, 1.0), x(n), step(n, options.initial_step);
    for (unsigned i = 0; i < n; ++i) {
      const FittedParameter& p = options.parameters[i];
      x[i] = (p.start - p.lower) / (p.upper - p.lower);
    }
    NloptState state{&eval, &start, &options.parameters, &progress};
    nlopt_set_lower_bounds(opt, lo.data());
    nlopt_set_upper_bounds(opt, hi.data());
    nlopt_set_initial_step(opt, step.data());
    nlopt_set_min_objective(opt, &nlopt_objective, &state);
    nlopt_set_maxeval(opt, options.max_evaluations);
    nlopt_set_xtol_rel(opt, options.relative_tolerance);
    double best = 0.0;
    const nlopt_result res = nlopt_optimize(opt, x.data(), &best);
    nlopt_destroy(opt);
    r.stop_reason = nlopt_reason(res);
    r.evaluations = state.evaluations + 1;
    if (res > 0 && best < r.start_cost) {
      r.fitted = with_unit_values(start, options.parameters, x.data());
      r.cost = best;
    }
    for (std::size_t i = 0; i < r.parameters.size(); ++i)
      r.parameters[i].value = r.fitted.*find_user_parameter(r.parameters[i].name)->real;
  }
  const auto fitted_means = r.cost == r.start_cost ? start_means : eval.means(r.fitted);
  for (std::size_t i = 0; i < targets.size(); ++i)
    for (CalibrationMetric k : calibration_metrics()) {
      const auto& v = targets[i].value[static_cast<int>(k)];
      if (!v) continue;
      const int m = static_cast<int>(k);
      r.rows.push_back({targets[i].task, k, *v, start_means[i][m], fitted_means[i][m],
                        Evaluator::residual(k, fitted_means[i][m], *v)});
    }
  return r;
}

std::string format_calibration_report(const CalibrationResult& r,
                                      const std::vector<std::string>& notes) {
  std::ostringstream os;
  os << "# User calibration report\n\n";
  for (const std::string& n : notes) os << "- " << n << "\n";
  os << "- objective (sum of squared residuals): " << format_fixed(r.start_cost, 4)
     << " at the start, " << format_fixed(r.cost, 4) << " fitted; " << r.evaluations
     << " evaluations of " << r.trials_per_evaluation
     << " teleop trials each; stop: " << r.stop_reason << "\n\n";
  os << "## Targets\n\n| task | metric | target | start | fitted | residual |\n| --- | --- | ---: "
        "| ---: | ---: | ---: |\n";
  for (const CalibrationRow& row : r.rows) {
    const bool rate = row.metric == CalibrationMetric::kSuccess;
    os << "| " << row.task << " | " << to_string(row.metric) << " | " << format_fixed(row.target, 3)
       << " | " << format_fixed(row.start, 3) << " | " << format_fixed(row.fitted, 3) << " | "
       << (rate ? format_fixed(row.residual, 3) : format_fixed(100.0 * row.residual, 1) + " %")
       << " |\n";
  }
  os << "\nResidual: (fitted - target) / target; for success_rate fitted - target. success_time_s: "
        "mean time of the successful trials (the timeout when none succeeded).\n\n";
  os << "## Fitted parameters\n\n| parameter | lower | upper | start | fitted |\n| --- | ---: | "
        "---: | ---: | ---: |\n";
  for (const FittedParameter& p : r.parameters)
    os << "| " << p.name << " | " << format_double(p.lower) << " | " << format_double(p.upper)
       << " | " << format_double(p.start) << " | " << format_double(p.value) << " |\n";
  return os.str();
}

}  // namespace tasc
