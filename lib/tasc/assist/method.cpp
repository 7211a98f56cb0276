#include "tasc/assist/method.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "tasc/assist/alignment.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"

namespace tasc {
namespace {

constexpr double kAboveTarget_m = 0.08;

// The point of the approach corridor [goal, entry] nearest p: the pull brings the hand onto the
// line it will come in along instead of straight at the goal, so a user still approaching from
// above is not dragged down through the object.
Eigen::Vector3d corridor_point(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                               const Eigen::Vector3d& entry) {
  const Eigen::Vector3d d = entry - goal;
  const double s =
      d.squaredNorm() > 0.0 ? std::clamp((p - goal).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return goal + s * d;
}

class Teleop final : public AssistMethod {
 public:
  const std::string& name() const override { return name_; }
  void start(const Pose&) override {}
  MethodOutput step(const MethodInput& in) override {
    MethodOutput out;
    out.twist << in.user_lin_mps, in.user_rot_radps;
    out.mode = AssistMode::kTeleop;
    return out;
  }

 private:
  std::string name_ = to_string(MethodId::kTeleop);
};

// What a goal-directed method helps with, per phase.
struct Recipe {
  CandidateRule rule = CandidateRule::kGraph;
  bool rotate_to_grasp = false;
  bool rotate_to_constraints = false;
  bool position_to_grasp = false;
  bool position_to_target = false;
  bool constraints_from_pairs = false;  // tasc-minus: ask the pair source, never the graph's edges
};

class GoalDirected final : public AssistMethod {
 public:
  GoalDirected(std::string name, Recipe recipe, const MethodContext& context,
               const MethodOptions& options)
      : name_(std::move(name)),
        recipe_(recipe),
        context_(context),
        options_(options),
        tracker_(*context.graph, tracker_options(recipe, context, options)) {}

  const std::string& name() const override { return name_; }

  void start(const Pose& world_from_tcp) override {
    tracker_.start(world_from_tcp.translation());
    R_tcp_at_grasp_ = world_from_tcp.linear();
    p_tcp_at_grasp_ = world_from_tcp.translation();
  }

  MethodOutput step(const MethodInput& in) override {
    const InteractionGraph& graph = *context_.graph;
    MethodOutput out;
    Vector6d user;
    user << in.user_lin_mps, in.user_rot_radps;
    const bool input = user.cwiseAbs().maxCoeff() > options_.input_threshold;
    const Phase before = tracker_.phase();
    const GoalTracker::Step s = in.hand
                                    ? tracker_.step(in.world_from_tcp.translation(), user, *in.hand)
                                    : tracker_.step(in.world_from_tcp.translation(), user,
                                                    in.close_command, in.open_command);
    if (s.phase == Phase::kInteraction && before == Phase::kGrasp) {
      R_tcp_at_grasp_ = in.world_from_tcp.linear();
      p_tcp_at_grasp_ = in.world_from_tcp.translation();
    }
    out.mode = s.phase == Phase::kInteraction ? AssistMode::kInteraction : AssistMode::kGrasp;
    out.goal = s.argmax;
    out.belief_updated = s.updated;
    out.node_probabilities = tracker_.node_probabilities();
    out.twist = user;

    const int goal = graph.node_index(s.argmax);
    if (goal < 0 || !input) return out;  // assistance only while the user gives input
    const double confidence = out.node_probabilities[goal];
    const Eigen::Matrix3d& R = in.world_from_tcp.linear();
    const Eigen::Vector3d& p = in.world_from_tcp.translation();

    std::optional<Eigen::Matrix3d> R_target;
    std::optional<Eigen::Vector3d> p_target;
    if (s.phase == Phase::kGrasp) {
      const auto& grasps = context_.node_grasps[static_cast<std::size_t>(goal)];
      const GraspChoice choice = choose_least_rotation(grasps, R);
      if (choice.index != GraspChoice::kNone) {
        if (recipe_.rotate_to_grasp) R_target = grasps[choice.index].world_from_grasp.linear();
        if (recipe_.position_to_grasp) {
          const Pose& g = grasps[choice.index].world_from_grasp;
          p_target = corridor_point(
              p, g.translation(), g.translation() - kDefaultPregraspDistance_m * g.linear().col(2));
        }
      }
    } else {
      const GraphNode* held = graph.find_node(s.grasped);
      const GraphNode& target = graph.nodes[static_cast<std::size_t>(goal)];
      // The held object turns with the hand: its axes now are R R_grasp^T A_node.
      const Eigen::Matrix3d R_hand = R * R_tcp_at_grasp_.transpose();
      if (recipe_.rotate_to_constraints && held != nullptr) {
        if (const std::vector<AxisConstraint>& constraints = constraints_for(held->id, target.id);
            !constraints.empty()) {
          std::vector<AlignmentTerm> terms;
          const Eigen::Matrix3d A = R_hand * held->axes_world;
          for (const AxisConstraint& c : constraints)
            terms.push_back(
                {A.col(c.actor_axis), target.axes_world.col(c.target_axis), c.sign, 1.0});
          R_target = solve_alignment(terms).rotation * R;
        }
      }
      if (recipe_.position_to_target && held != nullptr) {
        // Put the held object's centre on the target's top: the TCP keeps its offset from it.
        const Eigen::Vector3d c_held = p + R_hand * (held->centre_world - p_tcp_at_grasp_);
        const Eigen::Vector3d top = target.centre_world +
                                    0.5 * target.extents_m.z() * target.axes_world.col(2) +
                                    0.5 * held->extents_m.z() * Eigen::Vector3d::UnitZ();
        p_target = corridor_point(p, p + (top - c_held),
                                  p + (top - c_held) + kAboveTarget_m * Eigen::Vector3d::UnitZ());
      }
    }
    if (R_target) {
      const Eigen::Vector3d w = rotation_assist(R, *R_target, true, confidence, options_.rotation);
      out.twist.tail<3>() += w;
    }
    if (p_target) {
      const PositionAssistOptions& po = options_.position;
      Eigen::Vector3d pull = po.gain_per_s * (*p_target - p);
      if (pull.norm() > po.max_speed_mps) pull *= po.max_speed_mps / pull.norm();
      const double alpha = std::clamp(
          (confidence - po.confidence_floor) / (1.0 - po.confidence_floor), 0.0, po.alpha_max);
      out.twist.head<3>() = (1.0 - alpha) * in.user_lin_mps + alpha * pull;
    }
    out.assist = out.twist - user;
    out.assisted = out.assist.cwiseAbs().maxCoeff() > 0.0;
    return out;
  }

 private:
  static GoalTrackerOptions tracker_options(const Recipe& recipe, const MethodContext& context,
                                            const MethodOptions& options) {
    GoalTrackerOptions o;
    o.belief = options.belief;
    o.rule = recipe.rule;
    o.grasp_radius_m = options.grasp_radius_m;
    o.graspable = graspable_nodes(context);
    return o;
  }
  // The constraints the method applies for held -> target: the graph edge's (tasc), or the pair
  // source's answer (tasc-minus, remembered for the trial).
  const std::vector<AxisConstraint>& constraints_for(const std::string& held,
                                                     const std::string& target) {
    static const std::vector<AxisConstraint> none;
    if (!recipe_.constraints_from_pairs) {
      const GraphEdge* e = context_.graph->find_edge(held, target);
      return e != nullptr ? e->constraints : none;
    }
    const auto key = std::make_pair(held, target);
    auto it = pair_constraints_.find(key);
    if (it == pair_constraints_.end())
      it = pair_constraints_.emplace(key, context_.pairs->constraints(held, target)).first;
    return it->second;
  }
  std::string name_;
  Recipe recipe_;
  const MethodContext& context_;
  MethodOptions options_;
  GoalTracker tracker_;
  Eigen::Matrix3d R_tcp_at_grasp_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_tcp_at_grasp_ = Eigen::Vector3d::Zero();
  std::map<std::pair<std::string, std::string>, std::vector<AxisConstraint>> pair_constraints_;
};

}  // namespace

std::vector<std::string> graspable_nodes(const MethodContext& context) {
  std::vector<std::string> out;
  for (std::size_t n = 0; n < context.node_grasps.size() && context.graph != nullptr; ++n)
    if (!context.node_grasps[n].empty()) out.push_back(context.graph->nodes[n].id);
  return out;
}

std::unique_ptr<AssistMethod> make_assist_method(MethodId method, const MethodContext& context,
                                                 const MethodOptions& options) {
  Recipe r;
  switch (method) {
    case MethodId::kTeleop:
      return std::make_unique<Teleop>();
    case MethodId::kTasc:
      r = {CandidateRule::kGraph, true, true, false, false};
      break;
    case MethodId::kTascMinus:
      r = {CandidateRule::kAllObjects, true, true, false, false, true};
      break;
    case MethodId::kVosa:
      r = {CandidateRule::kAllObjects, false, false, true, true};
      break;
    case MethodId::kMaxentIoc:
      r = {CandidateRule::kAllObjects, true, false, true, true};
      break;
  }
  if (context.graph == nullptr || context.node_grasps.size() != context.graph->nodes.size())
    throw std::invalid_argument("make_assist_method: context needs a graph and grasps per node");
  if (r.constraints_from_pairs && context.pairs == nullptr)
    throw std::invalid_argument(
        "make_assist_method: tasc-minus needs the pair queries (context.pairs)");
  return std::make_unique<GoalDirected>(to_string(method), r, context, options);
}

}  // namespace tasc
