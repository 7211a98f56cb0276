#pragma once
// Calibration of simulated users on unassisted (teleop) trials (docs/replay.md "Calibration").
// Targets are per-task means (completion time, path length, inputs, success where given), from a
// CSV (the paper's Teleop row: datasets/calibration/paper-sim-teleop.csv) or from recorded teleop
// traces. Statistics the traces show directly (key steps, hold durations, reaction gaps, think
// pauses) set their parameters without fitting; a named subset of the others is fitted, within
// bounds, by NLopt's Subplex (derivative-free: the objective is a step function of the
// parameters) on simulated teleop trials with fixed seeds (common random numbers), so the
// objective, and the fitted profile, are deterministic.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tasc/sim/replay.hpp"
#include "tasc/sim/user_profile.hpp"

namespace tasc {

// kSuccessTime: the mean completion time of the successful trials only (the paper's real-robot
// table reports the execution time of its trials next to a success rate below 1); a task with no
// successful simulated trial scores the trial timeout.
enum class CalibrationMetric { kCompletionTime, kPathLength, kInputs, kSuccess, kSuccessTime };
inline constexpr int kCalibrationMetricCount = 5;
const char* to_string(CalibrationMetric m);  // the targets CSV column names
const std::vector<CalibrationMetric>& calibration_metrics();

struct CalibrationTarget {
  std::string task;
  std::optional<double> value[kCalibrationMetricCount];  // per CalibrationMetric; empty = none
  std::size_t trials = 0;  // trials the means come from (traces; 0 for a table)
};
// Targets CSV: header task,completion_time_s,path_length_m,inputs[,success_rate][,success_time_s];
// '#' lines are comments; an empty cell is "not given". InputError(file, "line N, column 'x'",
// ...) otherwise.
std::vector<CalibrationTarget> read_calibration_targets(const std::filesystem::path& file);

// What teleop traces show directly (keyboard traces; NaN where the traces have no such event).
struct TraceStatistics {
  double dt_s = 0.0;
  double key_translation_step_m = 0.0;  // median TCP step on a tick with one translation key
  double key_rotation_step_rad = 0.0;   // median TCP turn on a tick with one rotation key
  double hold_mean_s = 0.0;             // mean length of runs (>= 2 ticks) of one held key
  double reaction_time_s = 0.0;     // most common idle gap between inputs (the look after a tap)
  double think_pause_mean_s = 0.0;  // mean idle gap longer than that by more than 2 ticks
  double think_pause_probability = 0.0;  // share of the idle gaps that are such think pauses, less
                                         // the three sub-goal pauses of a trial
  double input_rate_hz = 0.0;            // input ticks per second of trial
  std::size_t holds = 0, gaps = 0, long_gaps = 0;
};
struct TraceTargets {
  std::vector<CalibrationTarget> targets;  // per task (sorted): mean time, path, inputs
  TraceStatistics statistics;              // over every trace
  std::size_t files = 0;
};
// Replay's trace files (<task>__<method>__<scene>__<seed>__<user>.csv) in `folder`. Only teleop
// traces are accepted: an assisted one (method part not teleop, or a tick whose mode is not
// teleop) is InputError(file, "method", ...): users are calibrated on unassisted trials only.
TraceTargets targets_from_traces(const std::filesystem::path& folder);
// Sets the parameters the statistics determine (those finite and > 0); returns their names.
std::vector<std::string> apply_trace_statistics(const TraceStatistics& s, UserOptions& user);

struct FittedParameter {
  std::string name;
  double lower = 0.0, upper = 0.0;  // bounds
  double start = 0.0, value = 0.0;
};
// "name" (the table's range) or "name:lo:hi"; UsageError("--fit") for an unknown name, bounds
// outside the table's range or lo >= hi.
FittedParameter parse_fit_parameter(const std::string& text, const UserOptions& start);

struct CalibrationOptions {
  std::vector<FittedParameter> parameters;
  int users = 10;          // simulated teleop users per task per evaluation
  std::uint64_t seed = 0;  // study seed of those users (the same at every evaluation)
  unsigned threads = 0;
  int max_evaluations = 80;
  double initial_step = 0.2;         // of each parameter's range
  double relative_tolerance = 1e-3;  // on the parameters (unit cube)
};

struct CalibrationRow {
  std::string task;
  CalibrationMetric metric;
  double target = 0.0, start = 0.0, fitted = 0.0;
  double residual = 0.0;  // (fitted - target) / target; success rate: fitted - target
};
struct CalibrationResult {
  UserOptions fitted;
  std::vector<FittedParameter> parameters;
  std::vector<CalibrationRow> rows;
  double start_cost = 0.0, cost = 0.0;  // sum of squared residuals
  int evaluations = 0;
  std::string stop_reason;
  std::size_t trials_per_evaluation = 0;
};
using CalibrationProgress = std::function<void(int evaluation, double cost, double best)>;
// Runs the calibration on prepared scenes (teleop only). UsageError("--targets") for a target
// task no scene has.
CalibrationResult calibrate_user(const std::vector<const ReplayScene*>& scenes,
                                 const std::vector<CalibrationTarget>& targets,
                                 const UserOptions& start, const ReplayOptions& base,
                                 const CalibrationOptions& options,
                                 const CalibrationProgress& progress = {});
// Markdown: targets vs start vs fitted with residuals; parameters with bounds.
std::string format_calibration_report(const CalibrationResult& r,
                                      const std::vector<std::string>& notes);

}  // namespace tasc
