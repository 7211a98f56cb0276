// `tasc infer`: replays a trial's motion through a goal predictor over an interaction graph and
// writes the per-tick posterior and a per-phase summary.
#include <spdlog/spdlog.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "cli/command.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/core/version.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/inference/goal_tracker.hpp"
#include "tasc/inference/prediction_summary.hpp"
#include "tasc/trace/trace.hpp"

namespace fs = std::filesystem;

namespace tasc::cli {

namespace {

struct InferArgs {
  std::string graph, trace, out;
  std::string model = "tasc";
  std::string format = "auto";
  double grasp_radius_m = GoalTrackerOptions{}.grasp_radius_m;
  double rationality = BeliefOptions{}.rationality;
  double decay = -1.0;  // < 0: the model's own
  bool overwrite = false;
};

// The tracker's options: the model's, with the flags' overrides.
GoalTrackerOptions tracker_options(const InferArgs& a, InferenceModel model) {
  GoalTrackerOptions o = GoalTrackerOptions::for_model(model);
  if (!(a.grasp_radius_m > 0.0)) throw UsageError("--grasp-radius-m", "must be positive");
  if (!(a.rationality > 0.0)) throw UsageError("--rationality", "must be positive");
  o.grasp_radius_m = a.grasp_radius_m;
  o.belief.rationality = a.rationality;
  if (a.decay >= 0.0) {
    if (a.decay > 1.0) throw UsageError("--decay", "must lie in [0, 1]");
    o.belief.decay = a.decay;
  }
  return o;
}

// The trace's true_goal and held names must be nodes of the graph (held may be 'unknown').
void check_trace_names(const InferArgs& a, const InteractionGraph& graph, const Trace& trace) {
  for (std::size_t i = 0; i < trace.ticks.size(); ++i) {
    const auto& g = trace.ticks[i].true_goal;
    if (trace.has_true_goal && !g.empty() && graph.node_index(g) < 0)
      throw InputError(a.trace, "tick " + std::to_string(i + 1) + ", column 'true_goal'",
                       "'" + g + "' is not a node of " + a.graph);
    const auto& h = trace.ticks[i].held;
    if (trace.has_held && !h.empty() && h != kUnknownHeld && graph.node_index(h) < 0)
      throw InputError(a.trace, "tick " + std::to_string(i + 1) + ", column 'held'",
                       "'" + h + "' is neither a node of " + a.graph + " nor 'unknown'");
  }
}

// Replays the trace through the tracker, writing posterior.csv (one row per tick); returns the
// ticks' predictions for the summary.
std::vector<PredictionTick> write_posterior(const InteractionGraph& graph, const Trace& trace,
                                            const GoalTrackerOptions& o, const fs::path& file) {
  GoalTracker tracker(graph, o);
  tracker.start(trace.ticks.front().eef_p_world);
  std::string held_before;  // the gripper state the previous tick left (with a held column)
  std::vector<std::string> header = {"t_s", "phase", "grasped"};
  for (const auto& n : graph.nodes) header.push_back("p_" + n.id);
  header.insert(header.end(), {"argmax", "true_goal", "correct"});
  std::vector<PredictionTick> predictions;
  AtomicFileWriter w(file);
  CsvWriter csv(w.stream(), header);
  for (std::size_t i = 0; i < trace.ticks.size(); ++i) {
    const TraceTick& tick = trace.ticks[i];
    Vector6d u;
    u << tick.user_lin_mps, tick.user_rot_radps;
    // With the gripper state logged, the phase follows what the hand held after the previous tick
    // (as the closed-loop method learns it); otherwise the close/open commands (fallback).
    GoalTracker::Step s;
    if (trace.has_held) {
      const std::string& now = i == 0 ? std::string() : trace.ticks[i - 1].held;
      HandEvent hand;
      if (held_before.empty() && !now.empty())
        hand = {HandEventKind::kGrasped, now == kUnknownHeld ? "" : now};
      else if (!held_before.empty() && now != held_before)
        hand = {HandEventKind::kReleased, ""};
      held_before = now;
      s = tracker.step(tick.eef_p_world, u, hand);
    } else {
      s = tracker.step(tick.eef_p_world, u, tick.gripper == GripperCommand::kClose,
                       tick.gripper == GripperCommand::kOpen);
    }
    csv.cell(tick.t_s).cell(to_string(s.phase)).cell(s.grasped);
    const Eigen::VectorXd p = tracker.node_probabilities();
    for (Eigen::Index k = 0; k < p.size(); ++k) csv.cell(p(k));
    csv.cell(s.argmax).cell(tick.true_goal);
    if (tick.true_goal.empty())
      csv.cell("");
    else
      csv.cell(s.argmax == tick.true_goal);
    csv.end_row();
    predictions.push_back({tick.t_s, s.phase, s.argmax, tick.true_goal});
  }
  w.commit();
  return predictions;
}

// summary.csv: one row per phase.
void write_summary(const InferArgs& a, const InteractionGraph& graph, const Trace& trace,
                   const std::vector<PredictionTick>& predictions, const fs::path& file) {
  AtomicFileWriter w(file);
  CsvWriter csv(w.stream(), {"trace", "graph", "model", "ticks", "phase", "counted_ticks",
                             "accuracy", "first_correct_s", "convergence_s", "argmax_switches"});
  for (const auto& [phase, name] : kPhaseNames) {
    const PhaseSummary s = summarise_phase(predictions, phase);
    csv.cell(fs::path(a.trace).filename().string())
        .cell(graph.scene)
        .cell(a.model)
        .cell(trace.ticks.size())
        .cell(name)
        .cell(s.ticks)
        .cell(s.accuracy)
        .cell(s.first_correct_s)
        .cell(s.convergence_s)
        .cell(s.switches)
        .end_row();
  }
  w.commit();
}

OrderedJson run_json(const InferArgs& a, const GoalTrackerOptions& o, const Trace& trace) {
  OrderedJson run;
  run["tool"] = std::string("tasc ") + version() + " (git " + git_revision() + ")";
  run["graph"] = a.graph;
  run["trace"] = a.trace;
  run["model"] = a.model;
  run["candidate_rule"] = to_string(o.rule);
  run["belief"] = {{"linear_scale", o.belief.value.linear_scale},
                   {"delta_m", o.belief.value.delta_m},
                   {"tau_s", o.belief.value.tau_s},
                   {"rationality", o.belief.rationality},
                   {"decay", o.belief.decay},
                   {"cap", o.belief.cap},
                   {"input_threshold", o.belief.input_threshold}};
  run["grasp_radius_m"] = o.grasp_radius_m;
  run["phase_from"] =
      trace.has_held ? "gripper state (the trace's held column)"
                     : "gripper commands, nearest centre within grasp_radius_m (no held column)";
  return run;
}

void run_infer(const InferArgs& a) {
  const std::optional<InferenceModel> model = inference_model_from_string(a.model);
  if (!model)
    throw UsageError("--model",
                     "expected " + names_of(kInferenceModelNames) + "; got '" + a.model + "'");
  const InteractionGraph graph = read_graph_json(a.graph);
  const Trace trace = read_trace_file(a.trace, resolve_trace_format(a.trace, a.format));
  if (trace.ticks.empty()) throw InputError(a.trace, "", "the trace has no ticks");
  const GoalTrackerOptions o = tracker_options(a, *model);
  check_trace_names(a, graph, trace);

  StagingFolder stage(a.out, a.overwrite);
  const std::vector<PredictionTick> predictions =
      write_posterior(graph, trace, o, stage.path() / "posterior.csv");
  write_summary(a, graph, trace, predictions, stage.path() / "summary.csv");
  write_json_file(stage.path() / "run.json", run_json(a, o, trace));
  stage.commit();
  const PhaseSummary g = summarise_phase(predictions, Phase::kGrasp);
  spdlog::info(
      "{} ticks; grasp-phase accuracy {} -> {}", trace.ticks.size(),
      std::isnan(g.accuracy) ? std::string("n/a (no true goal)") : format_fixed(g.accuracy, 3),
      a.out);
}

}  // namespace

void add_infer_command(CLI::App& sub) {
  auto a = std::make_shared<InferArgs>();
  sub.add_option("--graph", a->graph, "graph.json (from build-graph)")->required();
  sub.add_option("--trace", a->trace, "trial trace: our CSV or the TASC authors' recording CSV")
      ->required();
  sub.add_option("--out", a->out, "output folder: posterior.csv, summary.csv, run.json")
      ->required();
  sub.add_option(
         "--model", a->model,
         "tasc (graph-restricted), tasc-minus (all objects), reference (the authors' predictor)")
      ->capture_default_str();
  sub.add_option("--format", a->format, "trace format: auto, tasc, tasc-recording")
      ->capture_default_str();
  sub.add_option("--grasp-radius-m", a->grasp_radius_m,
                 "a close command grasps the nearest object within this distance")
      ->capture_default_str();
  sub.add_option("--rationality", a->rationality, "likelihood sharpness beta (1/temperature)")
      ->capture_default_str();
  sub.add_option("--decay", a->decay,
                 "log-belief decay per update in [0, 1] (default: the model's, 0.95)");
  sub.add_flag("--overwrite", a->overwrite, "replace an existing output folder");
  sub.callback([a] { run_infer(*a); });
}

}  // namespace tasc::cli
