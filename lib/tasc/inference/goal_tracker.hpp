#pragma once
// Online goal inference over a trial (TASC paper Sec. III-C): the belief filter restricted to the
// candidate set of the current phase, with the phase switched by the gripper:
//   grasp phase        candidates = graph.grasp_candidates(rule)          (gripper open)
//   close command      the candidate nearest the EEF (within grasp_radius_m) becomes grasped;
//                      if none is near, the grasp failed and the phase stays
//   interaction phase  candidates = graph.interaction_candidates(grasped, rule)
//   open command       release: back to the grasp phase
// Each phase change re-initialises the belief with the distance prior. When the hand's state is
// known (closed loop: the world's attach and release events; a logged trace with a `held`
// column), step(eef, u, HandEvent) switches on what the hand did instead: a close that grasped
// nothing keeps the grasp phase, and the grasped object is the one the hand holds. The
// close-command rule (nearest centre within grasp_radius_m) is the fallback without a hand state.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/graph/graph.hpp"
#include "tasc/inference/belief.hpp"

namespace tasc {

// Phase (kGrasp, kInteraction) and its names are in core/formats.hpp (infer's summary.csv).

// The goal predictors of `tasc infer --model`.
enum class InferenceModel {
  kTasc,       // graph-restricted candidates, our value function
  kTascMinus,  // every object a candidate
  kReference,  // the TASC authors' predictor and candidate rule
};
inline constexpr NameTable<InferenceModel, 3> kInferenceModelNames = {
    {{InferenceModel::kTasc, "tasc"},
     {InferenceModel::kTascMinus, "tasc-minus"},
     {InferenceModel::kReference, "reference"}}};
inline const char* to_string(InferenceModel m) { return detail::name_in(kInferenceModelNames, m); }
inline std::optional<InferenceModel> inference_model_from_string(std::string_view name) {
  return detail::value_in(kInferenceModelNames, name);
}

// What the hand did since the last tick.
enum class HandEventKind { kNone, kGrasped, kReleased };
struct HandEvent {
  HandEventKind kind = HandEventKind::kNone;
  std::string
      node;  // kGrasped: the held object's node id; "" or not a node: unknown (nearest centre)
};

struct GoalTrackerOptions {
  BeliefOptions belief = BeliefOptions::ours();
  CandidateRule rule = CandidateRule::kGraph;
  // Grasp phase: only these nodes are candidates (the objects with a grasp candidate, see
  // docs/replay.md "Graspable"); nullopt: no restriction (infer over a graph without grasps).
  std::optional<std::vector<std::string>> graspable;
  double grasp_radius_m = 0.12;  // TCP to object centre, for deciding what a close command grasped

  static GoalTrackerOptions for_model(InferenceModel model);
};

class GoalTracker {
 public:
  GoalTracker(const InteractionGraph& graph, GoalTrackerOptions options);

  void start(const Eigen::Vector3d& eef_world);  // grasp phase, nothing held

  struct Step {
    Phase phase = Phase::kGrasp;
    std::string grasped;  // node id, "" in the grasp phase
    bool phase_changed = false;
    bool updated = false;  // the belief moved (the tick had input)
    std::string argmax;    // node id, "" when there is no candidate
  };
  // One tick: gripper command first (it may change the phase), then the belief update with the
  // user's action (6 entries: linear m/s, angular rad/s) from the EEF position of this tick.
  Step step(const Eigen::Vector3d& eef_world, const Eigen::Matrix<double, 6, 1>& user_action,
            bool close_command, bool open_command);
  // One tick with the hand's state known: the phase follows the hand event, not the commands.
  Step step(const Eigen::Vector3d& eef_world, const Eigen::Matrix<double, 6, 1>& user_action,
            const HandEvent& hand);

  Phase phase() const { return phase_; }
  const std::string& grasped() const { return grasped_; }
  const std::vector<std::string>& candidates() const { return candidates_; }
  // Probability per graph node (graph order); 0 for nodes outside the candidate set.
  Eigen::VectorXd node_probabilities() const;
  const BeliefFilter& belief() const { return belief_; }

 private:
  void enter(Phase phase, const Eigen::Vector3d& eef_world);
  std::string nearest_node(const Eigen::Vector3d& eef_world) const;  // within grasp_radius_m, or ""
  Step finish(const Eigen::Vector3d& eef_world, const Eigen::Matrix<double, 6, 1>& user_action,
              bool changed);
  const InteractionGraph& graph_;
  GoalTrackerOptions options_;
  BeliefFilter belief_;
  Phase phase_ = Phase::kGrasp;
  std::string grasped_;
  std::vector<std::string> candidates_;
};

}  // namespace tasc
