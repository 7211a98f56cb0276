#include "tasc/sim/user_model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "tasc/assist/alignment.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/sim/user_profile.hpp"

namespace tasc {
namespace {

const char* const kAxisName[3][2] = {
    {"key_x-", "key_x+"}, {"key_y-", "key_y+"}, {"key_z-", "key_z+"}};
const char* const kRotName[3][2] = {
    {"key_roll-", "key_roll+"}, {"key_pitch-", "key_pitch+"}, {"key_yaw-", "key_yaw+"}};

Eigen::Vector3d noise3(Rng& rng, double sigma) {
  if (sigma <= 0.0) return Eigen::Vector3d::Zero();
  // Drawn in a fixed order (x, y, z): argument evaluation order is unspecified in C++.
  const double x = rng.normal(0.0, sigma);
  const double y = rng.normal(0.0, sigma);
  const double z = rng.normal(0.0, sigma);
  return {x, y, z};
}

// Stages in which the user is after a grasp (its orientation goal is "roughly right").
bool grasping(UserStage s) { return s == UserStage::kApproach || s == UserStage::kDescend; }

int largest_axis(const Eigen::Vector3d& v) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(v[i]) > std::abs(v[k])) k = i;
  return k;
}

}  // namespace

bool UserCommand::any() const {
  return lin_mps.cwiseAbs().maxCoeff() > 0.0 || rot_radps.cwiseAbs().maxCoeff() > 0.0 ||
         gripper != GripperCommand::kNone;
}

const char* to_string(UserStage s) {
  switch (s) {
    case UserStage::kApproach:
      return "approach";
    case UserStage::kDescend:
      return "descend";
    case UserStage::kTransport:
      return "transport";
    case UserStage::kLower:
      return "lower";
    case UserStage::kPull:
      return "pull";
    case UserStage::kDone:
      return "done";
    case UserStage::kBackOff:
      return "back_off";
  }
  return "approach";
}

void UserOptions::validate() const {
  // The ranges of the one parameter table (user_profile.cpp); the error names the field and the
  // rule (the CLI names the flag or the profile that set it).
  for (const UserParameter& p : user_parameters()) {
    const std::string violation = user_parameter_violation(p, user_parameter_value(*this, p));
    if (!violation.empty()) throw InputError("UserOptions", p.name, violation);
  }
}

SimulatedUser::SimulatedUser(const UserOptions& options, const RelationTruth& task,
                             std::uint64_t seed)
    : SimulatedUser(options, std::vector<RelationTruth>{task}, seed) {}

SimulatedUser::SimulatedUser(const UserOptions& options, std::vector<RelationTruth> sequence,
                             std::uint64_t seed)
    : options_(options),
      sequence_(std::move(sequence)),
      rng_(seed),
      behaviour_rng_(Rng(seed).fork(1)) {
  options_.validate();
  if (sequence_.empty()) throw std::invalid_argument("SimulatedUser: no relation to pursue");
  task_ = sequence_.front();
}

int SimulatedUser::reaction_ticks(double dt_s) const {
  return static_cast<int>(std::lround(options_.reaction_time_s / dt_s));
}

void SimulatedUser::on_grasp_result(GraspEvent event, const std::string& object) {
  if (event == GraspEvent::kAttached && object == task_.actor) {
    stage_ = task_kind_from_action(task_.action) == TaskKind::kOpen ? UserStage::kPull
                                                                    : UserStage::kTransport;
    goal_rotation_.reset();
    pause_pending_ = true;  // a sub-goal reached
    return;
  }
  if (event == GraspEvent::kAttached || event == GraspEvent::kFailed) {
    ++failed_grasps_;  // nothing, or the wrong object, in the hand: open and try again
    open_pending_ = true;
    pause_pending_ = true;  // a surprise
    stage_ = UserStage::kApproach;
  }
}

Pose SimulatedUser::object_pose_for(const Eigen::Matrix3d& R_obj, const WorldObject& actor,
                                    const WorldObject& target, const ObjectGeometry& tg) const {
  // Lowest part of the held object in that orientation (offset from its centre).
  const Eigen::Vector3d low =
      mesh_geometry(actor.shape.mesh, make_pose(R_obj, Eigen::Vector3d::Zero())).lowest_world;
  Eigen::Vector3d centre;
  switch (task_kind_from_action(task_.action)) {
    case TaskKind::kInsert:
      centre << tg.top_centre_world.x() - low.x(), tg.top_centre_world.y() - low.y(),
          tg.top_z - options_.insert_depth_m - low.z();
      break;
    case TaskKind::kHit:
      centre << tg.top_centre_world.x() - low.x(), tg.top_centre_world.y() - low.y(),
          tg.top_z - low.z();
      break;
    default: {
      // Relations of the sequence that share this target put their actors side by side along
      // the target's axis 0 (one slot: its top centre).
      std::size_t slots = 0, slot = 0;
      for (std::size_t k = 0; k < sequence_.size(); ++k)
        if (sequence_[k].target == task_.target) {
          if (k == index_) slot = slots;
          ++slots;
        }
      Eigen::Vector3d top = tg.top_centre_world;
      if (slots > 1)
        top += (static_cast<double>(slot) - 0.5 * static_cast<double>(slots - 1)) *
               target.shape.size_m.x() / (2.0 * static_cast<double>(slots)) *
               target.world_from_object.linear().col(0);
      centre << top.x(), top.y(), tg.top_z + options_.place_clearance_m - low.z();
      break;
    }
  }
  return make_pose(R_obj, centre);
}

Pose SimulatedUser::choose_grasp(const KinematicWorld& world, const Pose& tcp) const {
  // The grasp that needs the least turning of the hand (a small preference for near ones),
  // re-chosen every decision: when the robot turns the hand toward another valid grasp, the
  // user goes along with it. Grasps that got the user stuck are avoided (back-off) while any
  // other is left.
  const int ia = world.object_index(task_.actor);
  Pose chosen = grasp_world_;
  double best = std::numeric_limits<double>::infinity();
  for (int with_bans = object_from_banned_tcp_.empty() ? 0 : 1; with_bans >= 0 && std::isinf(best);
       --with_bans)
    for (const GraspFrame& g : world.grasp_frames(static_cast<std::size_t>(ia))) {
      if (with_bans && banned(world, g.world_from_grasp)) continue;
      const double score = geodesic_angle(g.world_from_grasp.linear(), tcp.linear()) +
                           0.5 * (g.world_from_grasp.translation() - tcp.translation()).norm();
      if (score < best) {
        best = score;
        chosen = g.world_from_grasp;
      }
    }
  return chosen;
}

Eigen::Matrix3d SimulatedUser::choose_goal_rotation(const KinematicWorld& world) const {
  // Chosen once after the grasp (the target does not move): the smallest rotation of the held
  // object that meets the constraints, then, when the constraints only involve the target's
  // vertical axis (so every turn about the vertical meets them too), the smallest extra turn
  // that leaves the hand within comfortable reach of the robot (a hammer is not swung with its
  // handle pointing away from the arm at full reach).
  const WorldObject& actor =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.actor))];
  const WorldObject& target =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.target))];
  const ObjectGeometry tg = object_geometry(target);
  const Pose object_from_tcp = actor.world_from_object.inverse() * world.world_from_tcp();
  std::vector<AlignmentTerm> terms;
  for (const AxisConstraint& c : task_.constraints)
    terms.push_back({actor.world_from_object.linear().col(c.actor_axis),
                     target.world_from_object.linear().col(c.target_axis), c.sign, 1.0});
  const Eigen::Matrix3d R_fix =
      terms.empty() ? Eigen::Matrix3d::Identity() : solve_alignment(terms).rotation;
  const Eigen::Matrix3d R_min = R_fix * actor.world_from_object.linear();
  bool vertical = true;
  for (const AxisConstraint& c : task_.constraints)
    vertical =
        vertical && std::abs(target.world_from_object.linear().col(c.target_axis).z()) > 0.99;
  if (!vertical) return R_min;
  Eigen::Matrix3d chosen = R_min;
  double best = std::numeric_limits<double>::infinity();
  for (int k = -6; k < 6; ++k) {
    const double yaw = k * kPi / 6.0;
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_min;
    const Pose g = object_pose_for(R, actor, target, tg) * object_from_tcp;
    const double reach = g.translation().head<2>().norm();
    // A hand pointing back at the robot (approach axis against the outward direction from the
    // base) needs the wrist folded: people avoid it.
    const Eigen::Vector2d out = g.translation().head<2>() / std::max(reach, 1e-9);
    const double back = std::max(0.0, -out.dot(g.linear().col(2).head<2>()));
    const double cost =
        std::abs(yaw) +
        options_.reach_weight_per_m * std::max(0.0, reach - options_.comfortable_reach_m) +
        options_.wrist_weight_rad * back;
    if (cost < best) {
      best = cost;
      chosen = R;
    }
  }
  return chosen;
}

void SimulatedUser::update_plan(const KinematicWorld& world, const Pose& tcp) {
  const int ia = world.object_index(task_.actor), it = world.object_index(task_.target);
  if (ia < 0 || it < 0)
    throw InputError("task", "actor/target",
                     "the world has no object '" + task_.actor + "' or '" + task_.target + "'");
  if (grasping(stage_))
    grasp_world_ = choose_grasp(world, tcp);
  else if (stage_ != UserStage::kBackOff && stage_ != UserStage::kPull && !goal_rotation_)
    goal_rotation_ = choose_goal_rotation(world);
}

SimulatedUser::Goal SimulatedUser::pull_goal(const KinematicWorld& world) const {
  // The hand where it would be with the front turned a step further along the arc.
  const WorldObject& actor =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.actor))];
  if (!actor.joint)
    throw InputError("task", "actor", "'" + task_.actor + "' is opened but has no hinge");
  const WorldJoint& j = *actor.joint;
  const double angle = std::min(options_.open_angle_rad, j.angle_rad + options_.pull_step_rad);
  const Pose object_from_tcp = actor.world_from_object.inverse() * world.world_from_tcp();
  return {j.pose_at(angle) * object_from_tcp, options_.waypoint_tolerance_m};
}

SimulatedUser::Goal SimulatedUser::stage_goal(const KinematicWorld& world) const {
  switch (stage_) {
    case UserStage::kBackOff:
      return {backoff_goal_, options_.waypoint_tolerance_m};
    case UserStage::kApproach: {
      Pose pre = grasp_world_;
      pre.translation() -= options_.pregrasp_distance_m * grasp_world_.linear().col(2);
      return {pre, options_.waypoint_tolerance_m};
    }
    case UserStage::kDescend:
      return {grasp_world_, options_.position_tolerance_m};
    case UserStage::kPull:
      return pull_goal(world);
    case UserStage::kTransport:
    case UserStage::kLower:
    case UserStage::kDone:
      break;
  }
  // After the grasp: the planned orientation of the held object and its goal position for the
  // task kind, above the goal while transporting.
  const WorldObject& actor =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.actor))];
  const WorldObject& target =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.target))];
  const Pose object_from_tcp = actor.world_from_object.inverse() * world.world_from_tcp();
  Pose goal =
      object_pose_for(*goal_rotation_, actor, target, object_geometry(target)) * object_from_tcp;
  if (stage_ == UserStage::kTransport) {
    goal.translation().z() += options_.approach_height_m;
    return {goal, options_.waypoint_tolerance_m};
  }
  return {goal, options_.position_tolerance_m};
}
int SimulatedUser::ticks_of(double s, double dt_s) const {
  return static_cast<int>(std::lround(s / dt_s));
}

int SimulatedUser::lognormal_ticks(double mean_s, double sigma, double dt_s) {
  // Lognormal with the given mean: mu = ln(mean) - sigma^2 / 2.
  const double mu = std::log(mean_s) - 0.5 * sigma * sigma;
  return ticks_of(std::exp(mu + sigma * behaviour_rng_.normal()), dt_s);
}

void SimulatedUser::think_pause(double dt_s) {
  // The pause includes the tick on which it starts (the caller returns no input on it).
  wait_ticks_ = std::max(
      wait_ticks_,
      std::max(0,
               lognormal_ticks(options_.think_pause_mean_s, options_.think_pause_sigma, dt_s) - 1));
}

int SimulatedUser::release_wait(double dt_s) {
  if (options_.think_pause_probability > 0.0 && options_.think_pause_mean_s > 0.0 &&
      behaviour_rng_.uniform() < options_.think_pause_probability)
    return lognormal_ticks(options_.think_pause_mean_s, options_.think_pause_sigma, dt_s);
  return ticks_of(options_.reaction_time_s, dt_s);
}

void SimulatedUser::commit_hold(const UserCommand& cmd, double dt_s) {
  hold_cmd_ = cmd;
  hold_left_ = std::max(2, lognormal_ticks(options_.hold_mean_s, options_.hold_sigma, dt_s)) - 1;
}

bool SimulatedUser::stalled(const Pose& perceived_tcp, double dt_s) {
  // Commanded vs seen motion since the anchor, rotation counted at 0.1 m per rad. Time counts
  // only while pressing; seeing the hand follow (30 % of the command) clears it.
  constexpr double kMetresPerRad = 0.1, kFollowedRatio = 0.3;
  const double commanded =
      (last_cmd_.lin_mps.norm() + kMetresPerRad * last_cmd_.rot_radps.norm()) * dt_s;
  if (commanded > 0.0 && counter_ticks_ == 0) {  // pressing against the robot is not being stuck
    stall_s_ += dt_s;
    stall_commanded_ += commanded;
  }
  const double moved =
      (perceived_tcp.translation() - stall_anchor_.translation()).norm() +
      kMetresPerRad * geodesic_angle(perceived_tcp.linear(), stall_anchor_.linear());
  if (moved >= kFollowedRatio * stall_commanded_) {
    stall_anchor_ = perceived_tcp;
    stall_s_ = stall_commanded_ = 0.0;
    return false;
  }
  return stall_s_ >= options_.stuck_time_s;
}

bool SimulatedUser::banned(const KinematicWorld& world, const Pose& world_from_grasp) const {
  constexpr double kSameGraspM = 0.03, kSameGraspRad = 0.5;
  const Pose& world_from_actor =
      world.objects()[static_cast<std::size_t>(world.object_index(task_.actor))].world_from_object;
  for (const Pose& b : object_from_banned_tcp_) {
    const Pose g = world_from_actor * b;
    if ((g.translation() - world_from_grasp.translation()).norm() < kSameGraspM &&
        geodesic_angle(g.linear(), world_from_grasp.linear()) < kSameGraspRad)
      return true;
  }
  return false;
}

void SimulatedUser::start_backoff(const KinematicWorld& world, const Pose& perceived_tcp) {
  stall_anchor_ = perceived_tcp;
  stall_s_ = stall_commanded_ = 0.0;
  if (backoffs_ >= options_.backoff_attempts) return;  // out of ideas: keeps pressing
  ++backoffs_;
  hold_left_ = 0;
  counter_ticks_ = 0;
  const int ia = world.object_index(task_.actor);
  const Pose& world_from_actor = world.objects()[static_cast<std::size_t>(ia)].world_from_object;
  if (stage_ == UserStage::kApproach || stage_ == UserStage::kDescend)
    object_from_banned_tcp_.push_back(world_from_actor.inverse() * grasp_world_);
  else if (world.held() == ia)
    object_from_banned_tcp_.push_back(world_from_actor.inverse() * world.world_from_tcp());
  if (world.hand_closed()) open_pending_ = true;
  backoff_goal_ = perceived_tcp;
  backoff_goal_.translation().z() += options_.backoff_distance_m;
  stage_ = UserStage::kBackOff;
  goal_rotation_.reset();
  pause_pending_ = true;  // a surprise
}

UserCommand SimulatedUser::act(const KinematicWorld& world, const Pose& perceived_tcp) {
  const double dt = world.dt_s();
  const UserCommand cmd = [&]() -> UserCommand {
    if (stage_ == UserStage::kDone) return {};
    if (options_.stuck_time_s > 0.0 && stalled(perceived_tcp, dt))
      start_backoff(world, perceived_tcp);
    if (wait_ticks_ > 0) {
      --wait_ticks_;
      return {};
    }
    if (hold_left_ > 0) {
      if (--hold_left_ == 0) wait_ticks_ = release_wait(dt);  // released: look again
      return hold_cmd_;
    }
    if (pause_pending_) {
      pause_pending_ = false;
      if (options_.think_pause_mean_s > 0.0) {
        think_pause(dt);
        return {};
      }
    }
    if (open_pending_) {
      open_pending_ = false;
      UserCommand open;
      open.gripper = GripperCommand::kOpen;
      open.events.emplace_back("key_gripper");
      return open;
    }
    return decide(world, perceived_tcp);
  }();
  last_cmd_ = cmd;
  return cmd;
}

UserCommand SimulatedUser::decide(const KinematicWorld& world, const Pose& perceived_tcp) {
  const double dt = world.dt_s();
  // A sub-goal reached: with think pauses on, the user stops here (this tick and the pause);
  // otherwise it goes on to the next stage's goal in the same decision.
  const auto pause_at_subgoal = [&]() {
    if (options_.think_pause_mean_s <= 0.0) return false;
    think_pause(dt);
    return true;
  };
  for (int pass = 0; pass < 3; ++pass) {
    update_plan(world, perceived_tcp);
    const Goal goal = stage_goal(world);
    last_goal_ = goal.world_from_tcp;
    const Eigen::Vector3d e_p = goal.world_from_tcp.translation() - perceived_tcp.translation() +
                                noise3(rng_, options_.position_noise_m);
    const Eigen::Vector3d e_r =
        so3_log(goal.world_from_tcp.linear() * perceived_tcp.linear().transpose()) +
        noise3(rng_, options_.rotation_noise_rad);
    if (pass == 0 && watch_for_fight(e_r.norm(), dt) && pause_at_subgoal()) return {};
    const bool at_position = e_p.norm() < goal.tolerance_m;
    const bool at_rotation = e_r.norm() < (grasping(stage_) ? options_.grasp_rotation_tolerance_rad
                                                            : options_.rotation_tolerance_rad);
    // The stage machine: on reaching the stage's goal, the user either moves on to the next
    // stage (and decides again, unless it pauses at the sub-goal) or acts with the gripper.
    const Reached reached = on_goal(at_position, at_rotation);
    if (reached.next) {
      stage_ = *reached.next;
      if (pause_at_subgoal()) return {};
      continue;
    }
    if (reached.command) return *reached.command;
    return steer(e_p, e_r, at_rotation, dt);
  }
  return {};
}

void SimulatedUser::next_relation() {
  if (index_ + 1 >= sequence_.size()) {
    stage_ = UserStage::kDone;
    return;
  }
  task_ = sequence_[++index_];
  stage_ = UserStage::kApproach;
  goal_rotation_.reset();
  object_from_banned_tcp_.clear();  // bans are per actor
  pause_pending_ = true;            // a sub-goal reached
}

bool SimulatedUser::watch_for_fight(double rotation_error, double dt_s) {
  // Fighting the robot: the last press turned the hand, yet the orientation error grew (the
  // assistance turns it toward another goal). The original user then stops turning for a while
  // and moves toward the object instead, which is what tells the robot the goal; with
  // counter-rotation it first presses back for counter_rotation_s and stops turning only if the
  // robot won (the error did not come down), after a pause. True: the robot won, pause now.
  const bool grew =
      last_was_rotation_ && rotation_error > last_rotation_error_ + options_.fight_margin_rad;
  bool lost = false;
  if (options_.counter_rotation_s > 0.0) {
    if (counter_ticks_ > 0) {
      if (--counter_ticks_ == 0 && rotation_error >= counter_start_error_) {
        translate_only_ticks_ = ticks_of(options_.fight_pause_s, dt_s);
        lost = true;
      }
    } else if (grew && translate_only_ticks_ == 0) {
      counter_ticks_ = std::max(1, ticks_of(options_.counter_rotation_s, dt_s));
      counter_start_error_ = last_rotation_error_;
    }
  } else if (grew) {
    translate_only_ticks_ = ticks_of(options_.fight_pause_s, dt_s);
  }
  last_rotation_error_ = rotation_error;
  last_was_rotation_ = false;
  if (lost && options_.think_pause_mean_s > 0.0) return true;
  if (translate_only_ticks_ > 0) --translate_only_ticks_;
  return false;
}

SimulatedUser::Reached SimulatedUser::on_goal(bool at_position, bool at_rotation) {
  const auto gripper = [](GripperCommand g) {
    UserCommand cmd;
    cmd.gripper = g;
    cmd.events.emplace_back("key_gripper");
    return cmd;
  };
  switch (stage_) {
    case UserStage::kBackOff:  // lifted clear: try another grasp
      if (at_position) return {UserStage::kApproach, std::nullopt};
      break;
    case UserStage::kApproach:  // while fighting, come closer rather than argue about the
                                // orientation
      if (at_position && (at_rotation || translate_only_ticks_ > 0))
        return {UserStage::kDescend, std::nullopt};
      break;
    case UserStage::kDescend:
      if (at_position && at_rotation) return {std::nullopt, gripper(GripperCommand::kClose)};
      break;
    case UserStage::kTransport:
      if (at_position && at_rotation) return {UserStage::kLower, std::nullopt};
      break;
    case UserStage::kLower:
      // Lowered: a relation judged at the release ends with it; the others are judged while held.
      if (at_position && at_rotation) {
        if (judged_at(task_kind_from_action(task_.action)) != JudgedAt::kRelease)
          return {std::nullopt, UserCommand{}};
        released_ = true;
        next_relation();
        return {std::nullopt, gripper(GripperCommand::kOpen)};
      }
      break;
    case UserStage::kPull:  // pulled as far as it meant to: holds (the trial judges while held)
      break;
    case UserStage::kDone:
      return {std::nullopt, UserCommand{}};
  }
  return {};
}

UserCommand SimulatedUser::steer(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r,
                                 bool at_rotation, double dt_s) {
  // Backing off is a straight lift; otherwise orientation is fixed only in the final stages, or
  // near the stage goal (nearer the goal above the target when carrying), or while countering.
  bool rotate = false;
  if (stage_ != UserStage::kBackOff) {
    const bool final_stage =
        stage_ == UserStage::kDescend || stage_ == UserStage::kLower || stage_ == UserStage::kPull;
    const double orient_within = stage_ == UserStage::kTransport
                                     ? options_.carry_orientation_distance_m
                                     : options_.orientation_distance_m;
    const bool countering = counter_ticks_ > 0;
    rotate =
        !at_rotation &&
        (countering || (translate_only_ticks_ == 0 && (final_stage || e_p.norm() < orient_within)));
  }
  const bool near = e_p.norm() < options_.tap_distance_m;
  UserCommand out = options_.model == UserModel::kKeyboard ? keyboard(e_p, e_r, rotate, dt_s, near)
                                                           : joystick(e_p, e_r, rotate);
  if (options_.model != UserModel::kKeyboard && options_.hold_mean_s > 0.0 && out.any())
    commit_hold(out, dt_s);
  if (stage_ != UserStage::kBackOff) last_was_rotation_ = out.rotation();
  return out;
}
UserCommand SimulatedUser::keyboard(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r,
                                    bool rotate, double dt_s, bool near) {
  UserCommand cmd;
  int kind = rotate ? 1 : 0;  // 0 translation, 1 rotation
  int axis = rotate ? largest_axis(e_r) : largest_axis(e_p);
  int sign = (rotate ? e_r[axis] : e_p[axis]) >= 0.0 ? 1 : 0;
  if (!rotate && std::abs(e_p[axis]) < 0.5 * options_.key_translation_step_m)
    return cmd;  // within a step
  bool tap = rotate ? e_r.norm() < 3.0 * options_.key_rotation_step_rad : near;
  if (options_.wrong_key_probability > 0.0 && rng_.uniform() < options_.wrong_key_probability) {
    const int k = static_cast<int>(rng_.uniform() * 12.0) % 12;
    kind = k / 6;
    axis = (k % 6) / 2;
    sign = k % 2;
    tap = true;  // a slip is a single press
  }
  const double s = sign == 1 ? 1.0 : -1.0;
  if (kind == 1) {
    cmd.rot_radps[axis] = s * options_.key_rotation_step_rad / dt_s;
    cmd.events.emplace_back(kRotName[axis][sign]);
  } else {
    cmd.lin_mps[axis] = s * options_.key_translation_step_m / dt_s;
    cmd.events.emplace_back(kAxisName[axis][sign]);
  }
  if (tap)
    wait_ticks_ = release_wait(dt_s);
  else if (options_.hold_mean_s > 0.0)
    commit_hold(cmd,
                dt_s);  // held for a drawn time, even past the goal: overshoot, then correction
  return cmd;
}

UserCommand SimulatedUser::joystick(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r,
                                    bool rotate) {
  UserCommand cmd;
  const double d = e_p.norm();
  if (d > 0.5 * options_.position_tolerance_m)
    cmd.lin_mps = options_.joystick_linear_mps *
                  std::min(1.0, d / options_.joystick_slow_distance_m) * e_p / d;
  if (rotate) {
    const double a = e_r.norm();
    cmd.rot_radps = options_.joystick_angular_radps *
                    std::min(1.0, a / options_.joystick_slow_angle_rad) * e_r / a;
  }
  if (cmd.any()) cmd.events.emplace_back("joystick");
  return cmd;
}

}  // namespace tasc
