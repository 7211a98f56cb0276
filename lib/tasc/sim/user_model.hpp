#pragma once
// Simulated users (docs/replay.md "User models"). A user pursues a hidden intended task (a
// ground-truth relation actor -> target) through the stages
//   approach (to 7 cm behind the grasp, along its approach) -> descend -> close ->
//   transport (to 8 cm above the goal pose) -> lower -> release (place) / contact (insert, hit)
//   ... or, for an articulated actor (open a hinged drawer front): close -> pull, a pull along
//   the hinge's arc (the goal a waypoint pull_step_rad ahead on the arc, up to open_angle_rad).
// A task of several relations (scale-fruits) is a sequence: after each release the user starts
// over at approach with the next relation's actor; relations that share a target put their
// actors side by side on it (slots along the target's axis 0).
// and reacts to what the robot does: each decision starts from the TCP pose it perceives
// (delayed by its reaction time, with perception noise on its own errors), so assistance that
// already turned the hand leaves it less to correct, and assistance toward the wrong goal makes
// it correct more. Its grasp is whichever valid grasp of the actor needs the least rotation from
// the current hand (re-chosen while approaching), and its orientation goal after the grasp is the
// smallest rotation that satisfies the relation's axis constraints.
//
//   keyboard  like the paper's simulation: one key per tick, +-x, +-y, +-z, +-roll, +-pitch,
//             +-yaw (world axes) or the gripper; a fixed step per press (5 mm, 0.075 rad); keys are
//             held while far from a stage goal and tapped (press, then wait for its reaction time)
//             when close; orientation is fixed only near the stage goal and only when its error
//             exceeds the user's tolerance; an occasional wrong key.
//   joystick  like the real setup: a continuous twist scaled to 0.1 m/s and 0.4 rad/s, slowing
//             down proportionally near the goal, rotation with the same tolerance rule.
//
// Human-like behaviours (docs/replay.md "Behaviours"), each off at its default so that the
// defaults (configs/users/default.yaml) are the original model: committed key holds (stick
// deflections) of a drawn length, with the overshoot and correction they cause; think pauses at
// sub-goals, after surprises and after releases; counter-rotation against assistance that turns
// the hand away from the user's goal; back-off and regrasp when the hand stops following.
// Every parameter is in the profile table (user_profile.hpp).
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/scene/scene.hpp"
#include "tasc/sim/task_check.hpp"
#include "tasc/sim/world.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

struct UserCommand {
  Eigen::Vector3d lin_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d rot_radps = Eigen::Vector3d::Zero();
  GripperCommand gripper = GripperCommand::kNone;
  std::vector<std::string> events;  // key names, e.g. "key_x+", "key_yaw-", "key_gripper"
  bool any() const;
  bool rotation() const { return rot_radps.cwiseAbs().maxCoeff() > 0.0; }
};

struct UserOptions {
  UserModel model = UserModel::kKeyboard;
  // Keyboard.
  double key_translation_step_m = 0.005;  // per press (one tick at 20 Hz: 0.1 m/s)
  double key_rotation_step_rad = 0.075;   // per press (the authors' simulation)
  double wrong_key_probability = 0.02;    // per press: a random motion key instead
  double tap_distance_m = 0.02;           // closer than this to a stage goal: tap, do not hold
  // Joystick (the real setup's scaling).
  double joystick_linear_mps = 0.1;
  double joystick_angular_radps = 0.4;
  double joystick_slow_distance_m = 0.03;  // proportional inside this distance
  double joystick_slow_angle_rad = 0.2;
  // Both.
  double reaction_time_s = 0.15;         // perception delay; also the wait after a tap
  double position_tolerance_m = 0.005;   // "there" for a stage goal
  double waypoint_tolerance_m = 0.015;   // for the intermediate stage goals (pre-grasp, above goal)
  double rotation_tolerance_rad = 0.12;  // orientation is fixed only beyond this error
  double grasp_rotation_tolerance_rad = 0.2;  // ... before the grasp: "roughly right" will do
  double orientation_distance_m = 0.10;       // ... and only within this distance of the stage goal
  double carry_orientation_distance_m = 0.25;  // ... or of the goal above the target, when carrying
  double position_noise_m = 0.002;             // perception noise on its own errors, per axis (std)
  double rotation_noise_rad = 0.02;
  double pregrasp_distance_m = kDefaultPregraspDistance_m;
  double approach_height_m = 0.08;    // transport to this far above the goal pose
  double place_clearance_m = 0.01;    // release this far above the target's top
  double insert_depth_m = 0.03;       // tip this far below the target's rim
  double comfortable_reach_m = 0.55;  // horizontal TCP distance from the base the user prefers
  double reach_weight_per_m = 20.0;   // rad of extra turn worth 1 m less reach
  double wrist_weight_rad = 3.0;      // rad of extra turn worth not pointing the hand back
  // When a rotation press is followed by a larger orientation error (the robot turns the other
  // way), the user stops turning for fight_pause_s and translates toward its goal instead.
  double fight_margin_rad = 0.01;
  double fight_pause_s = 1.0;
  // Key holds: > 0 commits a held key (a stick deflection) for a lognormal duration of this mean
  // (at least two ticks), even past the goal, then releases it for the reaction time. 0: the
  // original model, which re-decides every tick and so stops exactly at the goal.
  double hold_mean_s = 0.0;
  double hold_sigma = 0.5;  // lognormal shape of the hold duration
  // Think pauses: > 0 pauses (no input) for a lognormal duration of this mean at each sub-goal
  // (stage change, grasp), after surprises (failed grasp, a fight, a back-off) and, with
  // think_pause_probability, after a released hold or tap instead of the reaction wait.
  double think_pause_mean_s = 0.0;
  double think_pause_sigma = 0.5;
  double think_pause_probability = 0.0;
  // Counter-rotation: > 0 makes a user who sees its orientation error grow (the robot turns the
  // hand away from its goal) press rotation keys back toward its goal for this long, whatever
  // the distance, before it stops turning for fight_pause_s. 0: the original fight rule (stop
  // turning as soon as a rotation press is followed by a larger error).
  double counter_rotation_s = 0.0;
  // Back-off: > 0 makes a user that has pressed this long (command time) without the hand
  // following at least 30 % of the commanded motion (a joint limit, a deadlock) open the hand,
  // lift it by backoff_distance_m and try another grasp, at most backoff_attempts times.
  double stuck_time_s = 0.0;
  double backoff_distance_m = 0.08;
  int backoff_attempts = 3;
  // Opening a hinged front: pull along the arc to this angle, a waypoint this far ahead at a time.
  double open_angle_rad = 1.0;
  double pull_step_rad = 0.2;
  // InputError("UserOptions", <field>, <rule>) for the first field that breaks its rule.
  void validate() const;
};

enum class UserStage { kApproach, kDescend, kTransport, kLower, kPull, kDone, kBackOff };
const char* to_string(UserStage s);

class SimulatedUser {
 public:
  SimulatedUser(const UserOptions& options, const RelationTruth& task, std::uint64_t seed);
  // A sequence of relations, pursued in order (at least one).
  SimulatedUser(const UserOptions& options, std::vector<RelationTruth> sequence,
                std::uint64_t seed);
  // The relation pursued now (index into the sequence).
  std::size_t relation_index() const { return index_; }
  // One decision. `perceived_tcp` is the TCP pose the user sees (the runner delays it by the
  // reaction time); the objects are read from the world.
  UserCommand act(const KinematicWorld& world, const Pose& perceived_tcp);
  // The runner reports grasp outcomes: a failed or wrong grasp makes the user open and retry.
  void on_grasp_result(GraspEvent event, const std::string& object);
  UserStage stage() const { return stage_; }
  int failed_grasps() const { return failed_grasps_; }
  int backoffs() const { return backoffs_; }
  // Backing off: a release now is a regrasp, not a drop.
  bool backing_off() const { return stage_ == UserStage::kBackOff; }
  bool released() const { return released_; }
  int reaction_ticks(double dt_s) const;
  // The TCP pose the user was steering toward at its last decision (for logs and checks).
  const Pose& last_goal() const { return last_goal_; }

 private:
  struct Goal {
    Pose world_from_tcp = Pose::Identity();
    double tolerance_m = 0.0;
  };
  // The stage machine's state (stage_) and plan (grasp_world_, goal_rotation_): update_plan
  // re-chooses the grasp while grasping and chooses the held object's goal orientation once after
  // the grasp; stage_goal only reads them.
  Pose choose_grasp(const KinematicWorld& world, const Pose& tcp) const;
  Eigen::Matrix3d choose_goal_rotation(const KinematicWorld& world) const;
  void update_plan(const KinematicWorld& world, const Pose& tcp);
  Goal stage_goal(const KinematicWorld& world) const;
  Goal pull_goal(const KinematicWorld& world) const;
  void next_relation();  // after a release: the next relation of the sequence, or done
  // Reaching the stage goal: the next stage, or a command (close, release, or nothing).
  struct Reached {
    std::optional<UserStage> next;
    std::optional<UserCommand> command;
  };
  Reached on_goal(bool at_position, bool at_rotation);
  UserCommand steer(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r, bool at_rotation,
                    double dt_s);
  bool watch_for_fight(double rotation_error, double dt_s);  // true: pause now (the robot won)
  // The held object's goal pose for its orientation R_obj: its lowest part placed for the task.
  Pose object_pose_for(const Eigen::Matrix3d& R_obj, const WorldObject& actor,
                       const WorldObject& target, const ObjectGeometry& tg) const;
  UserCommand keyboard(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r, bool rotate,
                       double dt_s, bool near);
  UserCommand joystick(const Eigen::Vector3d& e_p, const Eigen::Vector3d& e_r, bool rotate);
  // Behaviours.
  int ticks_of(double s, double dt_s) const;
  int lognormal_ticks(double mean_s, double sigma, double dt_s);
  void think_pause(double dt_s);  // at a sub-goal or after a surprise
  int release_wait(double dt_s);  // after a released hold or tap
  void commit_hold(const UserCommand& cmd, double dt_s);
  bool stalled(const Pose& perceived_tcp, double dt_s);  // back-off trigger
  void start_backoff(const KinematicWorld& world, const Pose& perceived_tcp);
  bool banned(const KinematicWorld& world, const Pose& world_from_grasp) const;
  UserCommand decide(const KinematicWorld& world, const Pose& perceived_tcp);

  UserOptions options_;
  std::vector<RelationTruth> sequence_;
  std::size_t index_ = 0;
  RelationTruth task_;  // sequence_[index_]
  Rng rng_;
  UserStage stage_ = UserStage::kApproach;
  Pose grasp_world_ = Pose::Identity();  // chosen grasp (world), kept while descending
  bool gripper_pending_ = false;         // close (or open) on the next decision
  bool open_pending_ = false;
  bool pause_pending_ = false;  // think pause at the next decision (sub-goal, surprise)
  bool released_ = false;
  int failed_grasps_ = 0;
  int wait_ticks_ = 0;                            // after a tap
  std::optional<Eigen::Matrix3d> goal_rotation_;  // held object's goal orientation, once chosen
  Pose last_goal_ = Pose::Identity();
  bool last_was_rotation_ = false;
  double last_rotation_error_ = 0.0;
  int translate_only_ticks_ = 0;
  // Behaviour state (drawn from behaviour_rng_, a stream of its own, so that the original
  // model's draws are the same with or without them).
  Rng behaviour_rng_;
  UserCommand hold_cmd_;
  int hold_left_ = 0;
  int counter_ticks_ = 0;
  double counter_start_error_ = 0.0;
  UserCommand last_cmd_;
  Pose stall_anchor_ = Pose::Identity();
  double stall_commanded_ = 0.0, stall_s_ = 0.0;
  int backoffs_ = 0;
  Pose backoff_goal_ = Pose::Identity();
  std::vector<Pose> object_from_banned_tcp_;  // grasps (actor frame) that got stuck
};

}  // namespace tasc
