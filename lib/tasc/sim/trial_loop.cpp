#include "tasc/sim/replay.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <map>
#include <sstream>
#include <tuple>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/sim/collision_rule.hpp"
#include "tasc/sim/replay_steps.hpp"

namespace tasc {
namespace {

// The required relations in their order (a sequence: scale-fruits has two).
std::vector<RelationTruth> required_relations(const ReplayScene& scene) {
  if (scene.truth.required.empty())
    throw InputError(scene.id, "truth.required", "the scene has no required relation to replay");
  std::vector<RelationTruth> out;
  for (const std::size_t r : scene.truth.required) {
    if (r >= scene.truth.relations.size())
      throw InputError(scene.id, "truth.required",
                       "relation index " + std::to_string(r) + " out of range");
    out.push_back(scene.truth.relations[r]);
  }
  return out;
}

std::string node_of(const ReplayScene& scene, const std::string& object) {
  for (std::size_t i = 0; i < scene.truth.objects.size(); ++i)
    if (scene.truth.objects[i].name == object) return scene.node_for_object[i];
  return "";
}

}  // namespace

// One tick of a trace: the user's command of this tick with the state it was issued in.
TraceTick trace_tick(double t_s, const Eigen::Vector3d& lin, const Eigen::Vector3d& rot,
                     GripperCommand gripper, const std::vector<std::string>& events,
                     const KinematicWorld& world, const MethodOutput& out) {
  TraceTick t;
  t.t_s = t_s;
  t.user_lin_mps = lin;
  t.user_rot_radps = rot;
  t.gripper = gripper;
  t.events = events;
  t.eef_p_world = world.world_from_tcp().translation();
  t.eef_q_world = Eigen::Quaterniond(world.world_from_tcp().linear());
  if (t.eef_q_world.w() < 0) t.eef_q_world.coeffs() *= -1.0;
  t.q_rad = world.q();
  t.assist = out.assist;
  t.mode = to_string(out.mode);
  t.assisted = out.assisted;
  return t;
}

// What the method learns on the next tick from the world's grasp report: the attach (with the
// node of the attached object) or the release.
HandEvent hand_event(const ReplayScene& scene, const KinematicWorld::StepReport& rep) {
  if (rep.grasp == GraspEvent::kAttached)
    return {HandEventKind::kGrasped, node_of(scene, rep.object)};
  if (rep.grasp == GraspEvent::kReleased) return {HandEventKind::kReleased, ""};
  return {};
}

// The trace's `held` cell after a tick: the held object's node, "unknown" without one, "" when
// none.
std::string held_cell(const ReplayScene& scene, const KinematicWorld& world) {
  if (world.held() < 0) return "";
  const std::string& node = scene.node_for_object[static_cast<std::size_t>(world.held())];
  return node.empty() ? kUnknownHeld : node;
}

MethodInput method_input(const KinematicWorld& world, const Eigen::Vector3d& lin,
                         const Eigen::Vector3d& rot, GripperCommand gripper) {
  MethodInput in;
  in.world_from_tcp = world.world_from_tcp();
  in.user_lin_mps = lin;
  in.user_rot_radps = rot;
  in.close_command = gripper == GripperCommand::kClose;
  in.open_command = gripper == GripperCommand::kOpen;
  return in;
}
TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec,
                                  const ReplayOptions& options, bool keep_trace) {
  std::unique_ptr<AssistMethod> method =
      make_assist_method(spec.method, scene.context, options.method);
  return run_closed_loop_trial(scene, spec, options, keep_trace, *method);
}

namespace {

// The trial's trace header: every column group, and the belief columns for an assisted method.
void start_trace(const ReplayScene& scene, const TrialSpec& spec, Trace& trace) {
  trace.source =
      spec.task + "/" + to_string(spec.method) + "/" + spec.scene + "/" + std::to_string(spec.seed);
  trace.has_q = trace.has_assist = trace.has_mode = trace.has_true_goal = trace.has_held = true;
  trace.has_goal = spec.method != MethodId::kTeleop;
  if (trace.has_goal)
    for (const GraphNode& n : scene.graph.nodes) trace.belief_nodes.push_back(n.id);
}

// Whether the trial ends after this tick (t_s: the time at its end), with r's success or failure:
// the failed-grasp limit, a deadlock, a contact (collisions on), then the task check at the
// moment the pursued relation is judged (judged_at: a place at release, insert and hit while
// held). The user hears the grasp result first.
bool trial_ends(const KinematicWorld::StepReport& rep, const std::vector<RelationTruth>& relations,
                const RelationTruth& relation, const ReplayOptions& options, double t_s,
                const KinematicWorld& world, SimulatedUser& user, TrialResult& r) {
  const TrialSpec& spec = r.spec;
  if (rep.grasp == GraspEvent::kAttached || rep.grasp == GraspEvent::kFailed) {
    user.on_grasp_result(rep.grasp, rep.object);
    if (user.failed_grasps() >= options.max_failed_grasps) {
      r.failure = TrialFailure::kFailedGraspLimit;
      return true;
    }
  }
  if (rep.deadlocked) {
    r.failure = TrialFailure::kDeadlock;
    return true;
  }
  if (rep.contact) {  // an irreversible disturbance of the scene (collisions on)
    spdlog::debug("{} t={:.2f}: disturbed: {} touched {}", spec.scene, t_s, rep.contact->part,
                  rep.contact->object);
    r.failure = TrialFailure::kDisturbed;
    return true;
  }
  const bool held = world.held() == world.object_index(relation.actor);
  const bool judged_now = judged_at(task_kind_from_action(relation.action)) == JudgedAt::kRelease
                              ? rep.grasp == GraspEvent::kReleased && rep.object == relation.actor
                              : held;
  if (judged_now) {
    const TaskStatus st = check_tasks({relation}, world, options.check);
    if (st.satisfied && &relation == &relations.back()) {
      // The last relation of the sequence: the task is done when every relation still holds.
      r.success = check_tasks(relations, world, options.check).satisfied;
      if (!r.success) r.failure = TrialFailure::kDropped;
      return true;
    }
    if (!st.satisfied && !held &&
        !user.backing_off()) {  // a back-off's release is a regrasp, not a drop
      r.failure = TrialFailure::kDropped;
      return true;
    }
  }
  return false;
}

// The trial's totals after its last tick (`ticks` ticks of dt_s): failure by timeout when nothing
// else ended it, completion time, inputs, the assisted fraction and goal accuracy.
void finish_result(const TrialSpec& spec, const SimulatedUser& user, const KinematicWorld& world,
                   const InputCounter& counter, std::size_t ticks, double dt, std::size_t assisted,
                   std::size_t counted, std::size_t correct, TrialResult& r) {
  if (!r.success && r.failure == TrialFailure::kNone) r.failure = TrialFailure::kTimeout;
  if (!r.success) {
    const Pose& g = user.last_goal();
    const Pose& c = world.world_from_tcp();
    spdlog::debug(
        "{}/{}/{}: {} in stage {}: TCP ({:.3f}, {:.3f}, {:.3f}), goal ({:.3f}, {:.3f}, {:.3f}), "
        "{:.2f} rad apart",
        to_string(spec.method), spec.scene, spec.seed, to_string(r.failure),
        to_string(user.stage()), c.translation().x(), c.translation().y(), c.translation().z(),
        g.translation().x(), g.translation().y(), g.translation().z(),
        geodesic_angle(g.linear(), c.linear()));
  }
  r.completion_time_s = static_cast<double>(ticks) * dt;
  const InputCounts& counts = counter.counts();
  r.inputs = counts.inputs;
  r.rotation_inputs = counts.rotation_inputs;
  r.presses = counts.presses;
  r.rotation_presses = counts.rotation_presses;
  if (!r.time_to_grasp_s) r.to_grasp = counts;
  r.assisted_fraction = static_cast<double>(assisted) / static_cast<double>(ticks);
  if (spec.method != MethodId::kTeleop && counted > 0)
    r.goal_accuracy = static_cast<double>(correct) / counted;
}

}  // namespace

TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec,
                                  const ReplayOptions& options, bool keep_trace,
                                  AssistMethod& robot) {
  const std::vector<RelationTruth> relations = required_relations(scene);
  KinematicWorld world(scene.objects, options.world);
  world.set_collision_rule(collision_rule(relations.front(), world));
  AssistMethod* method = &robot;
  method->start(world.world_from_tcp());
  SimulatedUser user(options.user, relations, spec.seed);
  for (const RelationTruth& rel : relations)
    if (world.object_index(rel.actor) < 0 || world.object_index(rel.target) < 0)
      throw InputError(scene.id, "truth.relations", "required relation names a missing object");
  const std::string first_actor = relations.front().actor;

  TrialResult r;
  r.spec = spec;
  r.user_model = options.user.model;
  const double dt = world.dt_s();
  const int delay = user.reaction_ticks(dt);
  std::deque<Pose> seen;  // TCP poses of the last `delay` ticks, oldest first
  if (keep_trace) start_trace(scene, spec, r.trace);
  std::size_t assisted = 0, counted = 0, correct = 0;
  const auto max_ticks = static_cast<std::size_t>(std::ceil(options.timeout_s / dt));
  std::size_t tick = 0;
  InputCounter counter;
  HandEvent hand;  // the world's grasp event of the previous tick, told to the method
  const RelationTruth* pursued = &relations.front();  // the relation the collision rule is for
  for (; tick < max_ticks; ++tick) {
    seen.push_back(world.world_from_tcp());
    if (static_cast<int>(seen.size()) > delay + 1) seen.pop_front();
    const UserStage stage_before = user.stage();
    // The relation pursued at this decision (a release that completes it moves the user on).
    const RelationTruth& relation = relations[user.relation_index()];
    if (&relation != pursued) {  // the next relation of a sequence: its actor, target and exemption
      world.set_collision_rule(collision_rule(relation, world));
      pursued = &relation;
    }
    const UserCommand cmd = user.act(world, seen.front());
    if (user.stage() != stage_before)
      spdlog::debug(
          "{} t={:.2f}: user {} -> {}", r.trace.source.empty() ? spec.scene : r.trace.source,
          static_cast<double>(tick) * dt, to_string(stage_before), to_string(user.stage()));
    MethodInput in = method_input(world, cmd.lin_mps, cmd.rot_radps, cmd.gripper);
    in.hand = hand;
    const MethodOutput out = method->step(in);
    const std::string true_goal =
        node_of(scene, out.mode == AssistMode::kInteraction ? relation.target : relation.actor);
    if (keep_trace) {
      TraceTick t = trace_tick(static_cast<double>(tick) * dt, cmd.lin_mps, cmd.rot_radps,
                               cmd.gripper, cmd.events, world, out);
      if (r.trace.has_goal) {
        t.goal = out.goal;
        t.belief.assign(out.node_probabilities.data(),
                        out.node_probabilities.data() + out.node_probabilities.size());
      }
      t.true_goal = true_goal;
      r.trace.ticks.push_back(std::move(t));
    }
    const Eigen::Vector3d before = world.world_from_tcp().translation();
    const KinematicWorld::StepReport rep = world.step(out.twist, cmd.gripper);
    r.path_length_m += (world.world_from_tcp().translation() - before).norm();
    hand = hand_event(scene, rep);
    if (keep_trace) r.trace.ticks.back().held = held_cell(scene, world);
    counter.add(cmd.events, cmd.any(), cmd.rotation());
    if (!r.time_to_grasp_s && rep.grasp == GraspEvent::kAttached && rep.object == first_actor) {
      r.time_to_grasp_s = static_cast<double>(tick + 1) * dt;
      r.to_grasp = counter.counts();
    }
    assisted += out.assisted ? 1 : 0;
    if (out.belief_updated && !true_goal.empty()) {
      ++counted;
      correct += out.goal == true_goal ? 1 : 0;
    }
    if (rep.grasp != GraspEvent::kNone)
      spdlog::debug("{} t={:.2f}: grasp {} {}", spec.scene, static_cast<double>(tick) * dt,
                    to_string(rep.grasp), rep.object);
    if (trial_ends(rep, relations, relation, options, static_cast<double>(tick + 1) * dt, world,
                   user, r))
      break;
  }
  finish_result(spec, user, world, counter, std::min(tick + 1, max_ticks), dt, assisted, counted,
                correct, r);
  return r;
}

}  // namespace tasc
