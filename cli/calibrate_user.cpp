// tasc calibrate-user: fits a named subset of the simulated user's parameters so that simulated
// teleop (unassisted) trials match per-task targets (a CSV of means, or recorded teleop traces
// whose directly visible statistics set their parameters first). A thin shell over
// lib/tasc/sim/user_calibration.
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "cli/prepared_cache_flags.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/core/version.hpp"
#include "tasc/sim/dataset_scenes.hpp"
#include "tasc/sim/user_calibration.hpp"
#include "tasc/sim/user_profile.hpp"

namespace tasc::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string dataset, targets, traces, profile, out, segmentation = "masks",
                                                      name = "fitted by tasc calibrate-user";
  std::vector<std::string> fit;
  int users = 10, max_evaluations = 80;
  std::uint64_t seed = 0;
  unsigned threads = 0;
  double timeout_s = 120.0;
  std::string collisions = WorldOptions{}.collisions ? "on" : "off";
  bool overwrite = false;
  PreparedCacheFlags prepared_cache;
};

OrderedJson report_json(const CalibrateArgs& a, const CalibrationResult& r,
                        const std::vector<std::string>& direct) {
  OrderedJson j;
  j["tool"] = "tasc calibrate-user";
  j["version"] = version();
  j["dataset"] = a.dataset;
  j["targets"] = a.targets.empty() ? a.traces : a.targets;
  j["start_profile"] = a.profile.empty() ? "(built-in defaults)" : a.profile;
  j["users_per_task"] = a.users;
  j["seed"] = a.seed;
  j["collisions"] = a.collisions;
  j["optimiser"] = "NLopt LN_SBPLX (Subplex)";
  j["evaluations"] = r.evaluations;
  j["stop_reason"] = r.stop_reason;
  j["start_cost"] = r.start_cost;
  j["cost"] = r.cost;
  j["set_from_traces"] = direct;
  OrderedJson params = OrderedJson::array();
  for (const FittedParameter& p : r.parameters)
    params.push_back({{"name", p.name},
                      {"lower", p.lower},
                      {"upper", p.upper},
                      {"start", p.start},
                      {"fitted", p.value}});
  j["parameters"] = params;
  OrderedJson rows = OrderedJson::array();
  for (const CalibrationRow& row : r.rows)
    rows.push_back({{"task", row.task},
                    {"metric", to_string(row.metric)},
                    {"target", row.target},
                    {"start", row.start},
                    {"fitted", row.fitted},
                    {"residual", row.residual}});
  j["targets_vs_fitted"] = rows;
  return j;
}

void run_calibrate(const CalibrateArgs& a) {
  if (a.dataset.empty())
    throw UsageError("--dataset", "the scenes to simulate the teleop trials in are required");
  if (a.out.empty()) throw UsageError("--out", "an output folder is required");
  if (a.targets.empty() == a.traces.empty())
    throw UsageError("--targets/--traces", "give exactly one of them");
  if (a.users < 1 || a.users > kMaxUsersPerCell)
    throw UsageError("--users", "must be in 1.." + std::to_string(kMaxUsersPerCell));
  if (a.max_evaluations < 1 || a.max_evaluations > 100000)
    throw UsageError("--max-evaluations", "must be in 1..100000");
  if (!segmentation_from_string(a.segmentation))
    throw UsageError("--segmentation", "expected masks or geometric; got '" + a.segmentation + "'");
  if (!(a.timeout_s > 0.0 && a.timeout_s <= 3600.0))
    throw UsageError("--timeout-s", "must be in (0, 3600]");
  UserProfile start;
  if (!a.profile.empty()) start = load_user_profile(a.profile);
  std::vector<CalibrationTarget> targets;
  std::vector<std::string> direct, notes;
  if (!a.targets.empty()) {
    targets = read_calibration_targets(a.targets);
    notes.push_back("targets: " + a.targets + " (per-task means)");
  } else {
    const TraceTargets t = targets_from_traces(a.traces);
    targets = t.targets;
    direct = apply_trace_statistics(t.statistics, start.user);
    const TraceStatistics& s = t.statistics;
    notes.push_back("targets: the per-task means of " + std::to_string(t.files) +
                    " teleop traces in " + a.traces);
    notes.push_back(
        "shown directly by the traces (set, not fitted): key step " +
        format_double(s.key_translation_step_m) + " m, key turn " +
        format_double(s.key_rotation_step_rad) + " rad, hold " + format_double(s.hold_mean_s) +
        " s (" + std::to_string(s.holds) + " holds), reaction gap " +
        format_double(s.reaction_time_s) + " s, think pause " +
        format_double(s.think_pause_mean_s) + " s (" + std::to_string(s.long_gaps) + " of " +
        std::to_string(s.gaps) + " gaps: probability " + format_double(s.think_pause_probability) +
        "), input rate " + format_double(s.input_rate_hz) + " Hz (reported, sets no parameter)");
  }
  CalibrationOptions co;
  co.users = a.users;
  co.seed = a.seed;
  co.threads = a.threads;
  co.max_evaluations = a.max_evaluations;
  for (const std::string& f : a.fit) {
    co.parameters.push_back(parse_fit_parameter(f, start.user));
    if (std::find(direct.begin(), direct.end(), co.parameters.back().name) != direct.end())
      throw UsageError(
          "--fit", co.parameters.back().name + " is set directly from the traces; do not fit it");
  }
  StagingFolder staging(a.out, a.overwrite);
  std::vector<std::string> tasks;
  for (const CalibrationTarget& t : targets) tasks.push_back(t.task);
  const DatasetScenes scenes = prepare_dataset_scenes(
      a.dataset, tasks,
      SceneSetupChoice{*segmentation_from_string(a.segmentation), a.seed, a.threads,
                       VlmKind::kOracle, prepared_cache_folder(a.prepared_cache, a.dataset)});
  ReplayOptions base;
  base.timeout_s = a.timeout_s;
  base.world.collisions = collisions_on(a.collisions);
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrationResult r = calibrate_user(
      scenes.views(), targets, start.user, base, co, [&](int k, double cost, double best) {
        spdlog::info("calibrate-user: evaluation {}/{}: cost {:.5f} (best {:.5f})", k,
                     co.max_evaluations, cost, best);
      });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info("calibrate-user: {} evaluations in {:.1f} s; cost {:.5f} -> {:.5f} ({})",
               r.evaluations, wall_s, r.start_cost, r.cost, r.stop_reason);
  std::vector<std::string> header = {
      "tasc user profile, fitted by `tasc calibrate-user` (docs/replay.md \"Calibration\") on "
      "unassisted (teleop) trials only",
      "targets: " + (a.targets.empty() ? a.traces : a.targets) +
          "; start: " + (a.profile.empty() ? "built-in defaults" : a.profile) + "; seed " +
          std::to_string(a.seed) + ", " + std::to_string(a.users) + " users per task",
      "fitted: "};
  for (const FittedParameter& p : r.parameters) header.back() += p.name + " ";
  if (!direct.empty()) {
    header.emplace_back("set from the traces: ");
    for (const std::string& d : direct) header.back() += d + " ";
  }
  for (std::string& h : header)
    while (!h.empty() && h.back() == ' ') h.pop_back();
  write_file_atomically(staging.path() / "profile.yaml",
                        format_user_profile(r.fitted, a.name, header));
  notes.push_back(
      "optimiser: NLopt LN_SBPLX (Subplex, derivative-free, bounded); common random numbers: the "
      "same " +
      std::to_string(r.trials_per_evaluation) + " teleop trials (seed " + std::to_string(a.seed) +
      ") at every evaluation");
  write_file_atomically(staging.path() / "calibration.md", format_calibration_report(r, notes));
  write_json_file(staging.path() / "calibration.json", report_json(a, r, direct));
  staging.commit();
  print_data(format_calibration_report(r, notes));
}

}  // namespace

void add_calibrate_user_command(CLI::App& sub) {
  auto a = std::make_shared<CalibrateArgs>();
  sub.add_option("--dataset", a->dataset,
                 "scene folders (with tasks) to simulate the teleop trials in");
  sub.add_option("--targets", a->targets,
                 "per-task targets CSV "
                 "(task,completion_time_s,path_length_m,inputs[,success_rate][,success_time_s])");
  sub.add_option("--traces", a->traces,
                 "or: a folder of teleop trace CSVs (replay --traces); assisted ones are refused");
  sub.add_option("--profile", a->profile, "start profile YAML (default: the built-in defaults)");
  sub.add_option("--fit", a->fit,
                 "parameters to fit: name or name:lo:hi (comma-separated or repeated)")
      ->delimiter(',');
  sub.add_option("--users", a->users, "simulated teleop users per task per evaluation")
      ->capture_default_str();
  sub.add_option("--seed", a->seed,
                 "seed of those users (common random numbers), grounding and grasps")
      ->capture_default_str();
  sub.add_option("--threads", a->threads,
                 "trials run in parallel (0 = all cores); the result does not depend on it")
      ->capture_default_str();
  sub.add_option("--max-evaluations", a->max_evaluations, "objective evaluations at most")
      ->capture_default_str();
  sub.add_option("--segmentation", a->segmentation,
                 "grounding of the (unused by teleop) graph: masks or geometric")
      ->capture_default_str();
  sub.add_option("--timeout-s", a->timeout_s, "a trial fails with 'timeout' after this long")
      ->capture_default_str();
  add_collisions_option(sub, a->collisions);
  sub.add_option("--name", a->name, "description written into the fitted profile")
      ->capture_default_str();
  sub.add_option("--out", a->out, "output folder: profile.yaml, calibration.md, calibration.json");
  sub.add_flag("--overwrite", a->overwrite, "replace an existing non-empty output folder");
  add_prepared_cache_flags(sub, a->prepared_cache);
  sub.callback([a] { run_calibrate(*a); });
}

}  // namespace tasc::cli
