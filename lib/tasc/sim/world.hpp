#pragma once
// The kinematic world of a replay (docs/replay.md): the FR3 with the Franka Hand driven by an
// end-effector twist through differential IK, and rigid objects that stay where they are unless
// held. No dynamics: a held object moves rigidly with the TCP; a released one stays at the pose it
// had (kinematic "resting" is judged by the task checks). With collisions on, every command period
// ends with a contact check of the hand and the held object (collision.hpp).
//
// Articulation is kinematic: a held object with a joint (the drawer front) follows the hand's
// motion projected onto its hinge. The commanded linear velocity at the TCP becomes a turn rate
// about the hinge (its component along the arc's tangent over the lever), clamped at the hinge's
// range; the arm executes only that turn (the hand held by the handle), so a pull along the
// radius or past the range is commanded but not followed, which the deadlock rule counts.
//
// Frames: world = FR3 base frame (synthetic scenes), z up, table top at z = 0. Twists are
// [v; w] in the world frame at the TCP (m/s, rad/s).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/robot/differential_ik.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/scene/scene.hpp"
#include "tasc/sim/collision.hpp"
#include "tasc/synth/object_library.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

// An articulated object's revolute joint in the world (its body does not move): the object turns
// about the line through point_world along axis_world (unit) by angle_rad in [lower_rad,
// upper_rad]; at angle 0 it has the pose of the scene (closed).
struct WorldJoint {
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_world = Eigen::Vector3d::UnitZ();
  double lower_rad = 0.0, upper_rad = 0.0;
  double angle_rad = 0.0;
  Pose world_from_object_at_zero = Pose::Identity();
  // world_from_object at `angle` (not clamped).
  Pose pose_at(double angle) const;
  // The signed angle (about axis_world) from lever a to lever b, both taken perpendicular to the
  // axis from point_world.
  double angle_between_levers(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const;
};
// The joint of an object with a hinge (object frame) at world_from_object; InputError(source,
// "hinge.axis_object", ...) when the axis is not a unit vector.
WorldJoint make_world_joint(const Hinge& hinge, const Pose& world_from_object,
                            const std::string& source);

struct WorldObject {
  std::string name;
  std::string category;
  Pose world_from_object = Pose::Identity();
  ObjectInstance shape;             // mesh (object frame), size, valid grasp regions
  std::optional<WorldJoint> joint;  // articulated objects (a drawer front) only
};

// Kinematic grasp model: closing the hand attaches the object when the TCP is within these
// tolerances of one of the object's valid grasps (synth GraspRegion frames, their jaw flips and,
// for solids of revolution, their rotations about axis 2).
struct GraspToleranceOptions {
  double position_m = 0.02;    // TCP to the grasp segment
  double approach_rad = 0.35;  // angle between TCP z and the grasp approach
  double closing_rad = 0.35;   // angle between TCP y and the closing line (either sign)
  int samples_per_region = 9;  // frames along a region's segment
  int symmetric_steps = 36;    // rotations about axis 2 for symmetric regions
};

struct WorldOptions {
  double control_rate_hz = 20.0;  // user / method command rate
  int substeps = 10;              // differential IK integration steps per command period
  LimitSet limits = kDefaultLimitSet;
  DifferentialIkOptions ik;
  // Deadlock = the arm has (almost) stopped following a real command for a while: a joint at its
  // bound or a singularity. The arm merely going slower than commanded (speed limits scale the
  // whole joint velocity, e.g. under a 2.5 rad/s assistance rotation) is not a deadlock, hence
  // a lower ratio and a longer time than DeadlockOptions' defaults.
  DeadlockOptions deadlock = [] {
    DeadlockOptions d;
    d.tracking_ratio_threshold = 0.1;
    d.duration_s = 1.0;
    return d;
  }();
  double max_linear_speed_mps = 3.0;  // FR3 Cartesian limits (fr3.md): commands are clipped
  double max_angular_speed_radps = 2.5;
  GraspToleranceOptions grasp;
  // Contact checks of the hand and the held object (collision.hpp); off = the hand may pass
  // through things, the world of issue 6. Off by default: the simulated users do not yet avoid
  // contact (they descend misaligned, transport at grasp height, tap 5 mm keys down to a
  // fingertip 0.25 mm above the table), so with checks on most trials of every method end
  // `disturbed` (docs/replay.md "Collisions: on and off").
  bool collisions = false;
  void validate() const;  // InputError("WorldOptions", field, ...)
};

enum class GraspEvent { kNone, kAttached, kFailed, kReleased };
const char* to_string(GraspEvent e);

// A valid grasp frame of an object, world frame.
struct GraspFrame {
  std::size_t object = 0;
  Pose world_from_grasp = Pose::Identity();
};

class KinematicWorld {
 public:
  KinematicWorld(std::vector<WorldObject> objects, const WorldOptions& options);

  // Joints at q (must be inside the limits), hand open, nothing held, objects at their poses.
  void reset(const Vector7d& q_rad);

  struct StepReport {
    Vector6d commanded = Vector6d::Zero();  // after the Cartesian clip
    Vector6d achieved = Vector6d::Zero();   // mean J qdot over the period
    bool limited = false;                   // a joint bound cut the motion
    bool deadlocked = false;                // latched: commanded motion not followed (ratio below
                              // deadlock.tracking_ratio_threshold) for deadlock.duration_s
                              // of commanded time; idle periods pause the clock
    GraspEvent grasp = GraspEvent::kNone;
    std::string object;              // attached / released object
    std::optional<Contact> contact;  // collisions on: a contact deeper than the tolerance
                                     // at the end of the period (the scene is disturbed)
  };
  // One command period: the gripper command first (close: attach or fail; open: release), then
  // the twist integrated over `substeps` differential-IK steps. Every commanded joint position
  // and velocity passes the limit guard (limit_guard.hpp): a violation is a bug and throws.
  StepReport step(const Vector6d& twist_world, GripperCommand gripper);

  double dt_s() const { return 1.0 / options_.control_rate_hz; }
  const Vector7d& q() const { return q_; }
  const Pose& world_from_tcp() const { return world_from_tcp_; }
  bool hand_closed() const { return hand_closed_; }
  int held() const { return held_; }  // object index, -1 when none
  const std::vector<WorldObject>& objects() const { return objects_; }
  int object_index(const std::string& name) const;  // -1 when absent
  const Fr3Model& model() const { return model_; }
  const WorldOptions& options() const { return options_; }
  // Every valid grasp frame of object i at its current pose (jaw flips included).
  std::vector<GraspFrame> grasp_frames(std::size_t object) const;
  // The valid grasp the TCP pose is within tolerance of, on any object not held.
  std::optional<GraspFrame> matching_grasp(const Pose& world_from_tcp) const;
  // Which contacts with the task's objects are allowed (collision_rule.hpp); before any call,
  // only the grasped object's. Takes effect from the next step().
  void set_collision_rule(const CollisionRule& rule);

 private:
  Fr3Model model_;
  WorldOptions options_;
  std::vector<WorldObject> objects_;
  std::vector<std::vector<Pose>> object_from_grasps_;  // per object, precomputed
  Fr3Data data_;
  Vector7d q_ = Vector7d::Zero();
  Pose world_from_tcp_ = Pose::Identity();
  bool hand_closed_ = false;
  int held_ = -1;
  Pose tcp_from_held_ = Pose::Identity();
  // The twist a held articulated object lets the hand make (see above), over a period of dt_s.
  Vector6d joint_twist(const WorldJoint& joint, const Vector6d& commanded, double dt_s) const;
  double stalled_s_ = 0.0;  // see step(): the deadlock rule of a replay
  double stalled_linear_s_ = 0.0, stalled_angular_s_ = 0.0;
  bool deadlocked_ = false;
  CollisionRule collision_rule_;
  std::shared_ptr<const CollisionChecker> collision_;  // built at the first step with collisions on
};

// The world of a scene's ground truth: every object rebuilt from its category and shape
// parameters. InputError(scene folder, ...) when the scene has no ground truth.
std::vector<WorldObject> world_objects_from_truth(const Scene& scene);

}  // namespace tasc
