#pragma once
// Assistance methods for replay (issue 6), behind one interface. Each tick a method sees the TCP
// pose and the user's command, runs its goal inference, and returns the twist the robot executes.
//
//   teleop      no help: the user's twist is executed as given.
//   tasc        TASC: graph-restricted candidates (grasp phase: nodes with out-degree > 0;
//               interaction phase: targets of the grasped node), rotation assistance only:
//               toward the least-rotation grasp of the most likely object, then toward R* of the
//               edge's axis constraints (Wahba). Translation is never altered.
//   tasc-minus  TASC without the interaction graph (the paper's ablation): it never reads graph
//               edges. Grasp phase: every graspable object is a candidate; interaction phase:
//               every other object. The constraints for the predicted (held, target) pair come
//               from the VLM provider, asked about that pair at run time with the constraints
//               prompt and no relation (MethodContext::pairs, cached per pair).
//   vosa        our implementation of the VOSA idea (vision-based intent over every visible
//               object, position assistance for pick-and-place): blends the user's translation
//               with a pull toward the predicted goal (its grasp before the grasp, the top of
//               the predicted target after); no orientation help (VOSA's pick-and-place assumes
//               top-down grasps), no object-object constraints.
//   maxent-ioc  MaxEnt IOC shared control (full pose assistance toward the predicted goal):
//               position and rotation toward the most likely object's grasp before the grasp,
//               position toward the predicted target after it; no object-object constraints.
// None of the baselines is the original authors' code; docs/replay.md says what each leaves out.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/assist/rotation_assist.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/graph/graph.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/inference/goal_tracker.hpp"

namespace tasc {

// TASC-minus's pair queries: the axis constraints of `held` acting on `target` (node ids), from a
// VLM asked about the pair with no relation. Implementations cache per pair and are thread-safe;
// they throw InputError when the provider has no answer (a recorded reply missing).
class PairConstraintSource {
 public:
  virtual ~PairConstraintSource() = default;
  virtual std::vector<AxisConstraint> constraints(const std::string& held,
                                                  const std::string& target) const = 0;
};

// Per scene, read-only, shared by every trial on it (and every thread).
struct MethodContext {
  const InteractionGraph* graph = nullptr;
  // Per graph node (graph order): grasp candidates with their jaw-flip twins (with_jaw_flips),
  // world frame. A node without candidates is not graspable: no goal-directed method makes it a
  // grasp-phase candidate (docs/replay.md "Graspable").
  std::vector<std::vector<GraspCandidate>> node_grasps;
  const PairConstraintSource* pairs = nullptr;  // required by tasc-minus; must outlive the method
};
// The ids of the nodes with at least one grasp candidate, in node order.
std::vector<std::string> graspable_nodes(const MethodContext& context);

struct PositionAssistOptions {
  double gain_per_s = 2.0;  // pull = gain (goal - p), clipped to max_speed
  double max_speed_mps = 0.1;
  // Arbitration alpha = clamp((p_max - confidence_floor) / (1 - confidence_floor), 0, alpha_max),
  // executed v = (1 - alpha) u + alpha pull (Dragan & Srinivasa style linear blending).
  double confidence_floor = 0.4;
  double alpha_max = 0.6;
};

struct MethodOptions {
  RotationAssistOptions rotation;
  PositionAssistOptions position;
  // Our belief (continuous value function) with rationality beta = 10. With beta = 1 a user moving
  // straight at a goal at 0.1 m/s (the keyboard step, the joystick scaling) changes the log-odds
  // by at most 2 L tau |u| = 0.016 per tick, so with the 0.95 decay they settle at 0.32 and the
  // belief never leaves the prior; beta = 10 lets it reach ~0.9 among six goals. The same value
  // for every method (it only changes how confident, not which goal is the argmax, up to the
  // prior).
  BeliefOptions belief = [] {
    BeliefOptions b = BeliefOptions::ours();
    b.rationality = 10.0;
    return b;
  }();
  double grasp_radius_m = 0.12;   // GoalTrackerOptions::grasp_radius_m
  double input_threshold = 1e-9;  // |user command| above this counts as input on the tick
};

struct MethodInput {
  Pose world_from_tcp = Pose::Identity();
  Eigen::Vector3d user_lin_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d user_rot_radps = Eigen::Vector3d::Zero();
  bool close_command = false;
  bool open_command = false;
  // What the hand did on the previous tick (closed loop: the world's attach / release event, the
  // node of the attached object). nullopt: no hand state, the phase follows the gripper commands
  // (nearest-centre rule, GoalTracker).
  std::optional<HandEvent> hand;
};

// What a method is doing on a tick: no help (teleop), or helping toward a grasp or an interaction
// (the goal tracker's phase). Written to traces as the `mode` column.
enum class AssistMode { kTeleop, kGrasp, kInteraction };
inline constexpr NameTable<AssistMode, 3> kAssistModeNames = {
    {{AssistMode::kTeleop, "teleop"},
     {AssistMode::kGrasp, "grasp"},
     {AssistMode::kInteraction, "interaction"}}};
inline const char* to_string(AssistMode m) { return detail::name_in(kAssistModeNames, m); }
inline std::optional<AssistMode> assist_mode_from_string(std::string_view name) {
  return detail::value_in(kAssistModeNames, name);
}

struct MethodOutput {
  Vector6d twist = Vector6d::Zero();   // executed [v; w], world frame
  Vector6d assist = Vector6d::Zero();  // twist - user command
  bool assisted = false;               // the method changed the command on this tick
  AssistMode mode = AssistMode::kTeleop;
  std::string goal;                    // most likely node id ("" when none)
  bool belief_updated = false;         // the tick moved the belief (it had input)
  Eigen::VectorXd node_probabilities;  // per graph node (empty for teleop)
};

class AssistMethod {
 public:
  virtual ~AssistMethod() = default;
  virtual const std::string& name() const = 0;
  // Start of a trial: nothing held, hand open.
  virtual void start(const Pose& world_from_tcp) = 0;
  virtual MethodOutput step(const MethodInput& input) = 0;
};

// The method's name: to_string(method) (core/formats.hpp, kMethodNames).
// `context` must outlive the method; tasc-minus needs context.pairs (std::invalid_argument).
std::unique_ptr<AssistMethod> make_assist_method(MethodId method, const MethodContext& context,
                                                 const MethodOptions& options = {});

}  // namespace tasc
