#include "tasc/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/sim/limit_guard.hpp"

namespace tasc {
namespace {

Pose rot_z(double angle_rad) {
  return make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ())),
                   Eigen::Vector3d::Zero());
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Clips the linear and angular parts of a twist to their norms' limits, keeping directions.
Vector6d clip_twist(const Vector6d& twist, double max_lin, double max_ang) {
  Vector6d out = twist;
  const double vl = out.head<3>().norm(), va = out.tail<3>().norm();
  if (vl > max_lin) out.head<3>() *= max_lin / vl;
  if (va > max_ang) out.tail<3>() *= max_ang / va;
  return out;
}

}  // namespace

Pose WorldJoint::pose_at(double angle) const {
  const Eigen::Matrix3d R(Eigen::AngleAxisd(angle, axis_world));
  return make_pose(R, point_world - R * point_world) * world_from_object_at_zero;
}

double WorldJoint::angle_between_levers(const Eigen::Vector3d& a_world,
                                        const Eigen::Vector3d& b_world) const {
  const auto lever = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d r = p - point_world;
    return Eigen::Vector3d(r - r.dot(axis_world) * axis_world);
  };
  const Eigen::Vector3d a = lever(a_world), b = lever(b_world);
  return std::atan2(axis_world.dot(a.cross(b)), a.dot(b));
}

WorldJoint make_world_joint(const Hinge& hinge, const Pose& world_from_object,
                            const std::string& source) {
  if (!hinge.axis_object.allFinite() ||
      std::abs(hinge.axis_object.norm() - 1.0) > kHingeAxisUnitTolerance)
    throw InputError(source, "hinge.axis_object", "expected a unit vector (norm 1 within 1e-6)");
  WorldJoint j;
  j.point_world = world_from_object * hinge.point_object;
  j.axis_world = world_from_object.linear() * hinge.axis_object;
  j.lower_rad = hinge.lower_rad;
  j.upper_rad = hinge.upper_rad;
  j.world_from_object_at_zero = world_from_object;
  return j;
}

Vector6d KinematicWorld::joint_twist(const WorldJoint& joint, const Vector6d& commanded,
                                     double dt_s) const {
  const Eigen::Vector3d r = world_from_tcp_.translation() - joint.point_world;
  const Eigen::Vector3d lever = r - r.dot(joint.axis_world) * joint.axis_world;
  const Eigen::Vector3d tangent = joint.axis_world.cross(lever);  // |tangent| = |lever|
  const double lever2 = lever.squaredNorm();
  Vector6d out = Vector6d::Zero();
  if (lever2 < 1e-8) return out;  // grasped on the axis: nothing to turn it with
  double rate = commanded.head<3>().dot(tangent) / lever2;
  rate = std::clamp(rate, (joint.lower_rad - joint.angle_rad) / dt_s,
                    (joint.upper_rad - joint.angle_rad) / dt_s);
  out.head<3>() = rate * tangent;
  out.tail<3>() = rate * joint.axis_world;
  return out;
}

const char* to_string(GraspEvent e) {
  switch (e) {
    case GraspEvent::kNone:
      return "none";
    case GraspEvent::kAttached:
      return "attached";
    case GraspEvent::kFailed:
      return "failed";
    case GraspEvent::kReleased:
      return "released";
  }
  return "none";
}

void WorldOptions::validate() const {
  const auto positive = [](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0.0))
      throw InputError("WorldOptions", field, "must be a positive number");
  };
  positive(control_rate_hz, "control_rate_hz");
  if (control_rate_hz > 1000.0)
    throw InputError("WorldOptions", "control_rate_hz", "must be at most 1000 (the FR3's 1 kHz)");
  if (substeps < 1 || substeps > 1000)
    throw InputError("WorldOptions", "substeps", "must be in 1..1000");
  positive(max_linear_speed_mps, "max_linear_speed_mps");
  positive(max_angular_speed_radps, "max_angular_speed_radps");
  positive(grasp.position_m, "grasp.position_m");
  positive(grasp.approach_rad, "grasp.approach_rad");
  positive(grasp.closing_rad, "grasp.closing_rad");
  if (grasp.samples_per_region < 1)
    throw InputError("WorldOptions", "grasp.samples_per_region", "must be >= 1");
  if (grasp.symmetric_steps < 1)
    throw InputError("WorldOptions", "grasp.symmetric_steps", "must be >= 1");
  ik.validate();
  deadlock.validate();
}

KinematicWorld::KinematicWorld(std::vector<WorldObject> objects, const WorldOptions& options)
    : model_(make_fr3_model(options.limits)), options_(options), objects_(std::move(objects)) {
  options_.validate();
  // Valid grasps in each object's frame: region samples, rotations about axis 2 for solids of
  // revolution, and the jaw-flip twin of each (the hand is symmetric under pi about its z).
  for (const WorldObject& o : objects_) {
    std::vector<Pose> frames;
    for (const GraspRegion& region : o.shape.grasps) {
      const std::vector<Pose> base = sample_grasp_frames(region, options_.grasp.samples_per_region);
      const int turns = region.symmetric_about_axis2 ? options_.grasp.symmetric_steps : 1;
      for (int k = 0; k < turns; ++k)
        for (const Pose& f : base) {
          const Pose g = rot_z(2.0 * kPi * k / turns) * f;
          frames.push_back(g);
          frames.push_back(g * rot_z(kPi));
        }
    }
    object_from_grasps_.push_back(std::move(frames));
  }
  reset(model_.q_home_rad);
}

void KinematicWorld::reset(const Vector7d& q_rad) {
  if (!within_limits(model_, q_rad, 1e-12))
    throw InputError("KinematicWorld", "q",
                     "start configuration outside the " +
                         std::string(limit_set_name(model_.limits.set)) + " joint limits");
  q_ = q_rad;
  world_from_tcp_ = forward_kinematics(model_, q_, data_);
  hand_closed_ = false;
  held_ = -1;
  stalled_s_ = stalled_linear_s_ = stalled_angular_s_ = 0.0;
  deadlocked_ = false;
}

int KinematicWorld::object_index(const std::string& name) const {
  for (std::size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<GraspFrame> KinematicWorld::grasp_frames(std::size_t object) const {
  std::vector<GraspFrame> out;
  if (object >= objects_.size()) return out;
  out.reserve(object_from_grasps_[object].size());
  for (const Pose& f : object_from_grasps_[object])
    out.push_back({object, objects_[object].world_from_object * f});
  return out;
}

std::optional<GraspFrame> KinematicWorld::matching_grasp(const Pose& world_from_tcp) const {
  std::optional<GraspFrame> best;
  double best_distance = options_.grasp.position_m;
  const Eigen::Vector3d z_tcp = world_from_tcp.linear().col(2),
                        y_tcp = world_from_tcp.linear().col(1);
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (static_cast<int>(i) == held_) continue;
    for (const Pose& f : object_from_grasps_[i]) {
      const Pose g = objects_[i].world_from_object * f;
      const double d = (g.translation() - world_from_tcp.translation()).norm();
      if (d > best_distance) continue;
      if (angle_between(z_tcp, g.linear().col(2)) > options_.grasp.approach_rad) continue;
      const double closing = angle_between(y_tcp, g.linear().col(1));
      if (std::min(closing, kPi - closing) > options_.grasp.closing_rad) continue;
      best_distance = d;
      best = GraspFrame{i, g};
    }
  }
  return best;
}

void KinematicWorld::set_collision_rule(const CollisionRule& rule) {
  collision_rule_ = rule;
  collision_.reset();
}

KinematicWorld::StepReport KinematicWorld::step(const Vector6d& twist_world,
                                                GripperCommand gripper) {
  StepReport report;
  if (!twist_world.allFinite())
    throw std::logic_error("KinematicWorld::step: non-finite twist command");
  if (gripper == GripperCommand::kClose && !hand_closed_) {
    hand_closed_ = true;
    if (const auto g = matching_grasp(world_from_tcp_)) {
      held_ = static_cast<int>(g->object);
      tcp_from_held_ = world_from_tcp_.inverse() * objects_[g->object].world_from_object;
      report.grasp = GraspEvent::kAttached;
      report.object = objects_[g->object].name;
    } else {
      report.grasp = GraspEvent::kFailed;
    }
  } else if (gripper == GripperCommand::kOpen && hand_closed_) {
    hand_closed_ = false;
    if (held_ >= 0) {
      report.grasp = GraspEvent::kReleased;
      report.object = objects_[held_].name;
    }
    held_ = -1;
  }

  report.commanded =
      clip_twist(twist_world, options_.max_linear_speed_mps, options_.max_angular_speed_radps);
  const double dt = dt_s() / options_.substeps;
  WorldJoint* joint = held_ >= 0 && objects_[held_].joint ? &*objects_[held_].joint : nullptr;
  const Eigen::Vector3d grasped_at = world_from_tcp_.translation();
  const double angle_at_grasp = joint != nullptr ? joint->angle_rad : 0.0;
  for (int s = 0; s < options_.substeps; ++s) {
    const Vector6d executed =
        joint != nullptr ? joint_twist(*joint, report.commanded, dt) : report.commanded;
    const DifferentialIkStep ik =
        differential_ik_step(model_, q_, executed, dt, options_.ik, data_);
    const Vector7d q_next = q_ + ik.qdot_rad_s * dt;
    guard_joint_command(model_.limits, q_, ik.qdot_rad_s, q_next);
    q_ = q_next;
    report.achieved += ik.twist_achieved / options_.substeps;
    report.limited = report.limited || ik.limited;
    // Stall time accumulates over commanded periods that are not followed, is cleared by one
    // that is, and pauses while nothing is commanded (a user tapping keys against a joint
    // bound, waiting between taps, is still deadlocked). Translation and rotation have a clock
    // each: an arm that still turns but can no longer move its hand toward the goal is stuck.
    const DeadlockOptions& d = options_.deadlock;
    const auto clock = [&](double& stalled, const Eigen::Vector3d& commanded,
                           const Eigen::Vector3d& achieved, double scale) {
      if (scale * commanded.norm() < d.min_commanded_speed) return;
      const double ratio = achieved.dot(commanded) / commanded.squaredNorm();
      stalled = ratio < d.tracking_ratio_threshold ? stalled + dt : 0.0;
    };
    clock(stalled_linear_s_, report.commanded.head<3>(), ik.twist_achieved.head<3>(), 1.0);
    clock(stalled_angular_s_, report.commanded.tail<3>(), ik.twist_achieved.tail<3>(),
          d.rotation_scale_m);
    stalled_s_ = std::max(stalled_linear_s_, stalled_angular_s_);
    if (stalled_s_ >= d.duration_s) deadlocked_ = true;
    if (joint != nullptr) {
      // The front follows the hand projected onto its hinge, within its range.
      world_from_tcp_ = forward_kinematics(model_, q_, data_);
      joint->angle_rad = std::clamp(
          angle_at_grasp + joint->angle_between_levers(grasped_at, world_from_tcp_.translation()),
          joint->lower_rad, joint->upper_rad);
    }
  }
  world_from_tcp_ = forward_kinematics(model_, q_, data_);
  if (joint != nullptr)
    objects_[held_].world_from_object = joint->pose_at(joint->angle_rad);
  else if (held_ >= 0)
    objects_[held_].world_from_object = world_from_tcp_ * tcp_from_held_;
  report.deadlocked = deadlocked_;
  if (options_.collisions) {
    if (!collision_)
      collision_ = std::make_shared<const CollisionChecker>(objects_, collision_rule_);
    report.contact = collision_->first_contact(objects_, world_from_tcp_, hand_closed_, held_);
  }
  return report;
}

std::vector<WorldObject> world_objects_from_truth(const Scene& scene) {
  if (!scene.truth)
    throw InputError(scene.folder.string(), "truth",
                     "the scene has no ground truth (replay needs it)");
  std::vector<WorldObject> out;
  for (const ObjectTruth& t : scene.truth->objects) {
    WorldObject o;
    o.name = t.name;
    o.category = t.category;
    o.world_from_object = t.world_from_object;
    o.shape =
        make_object_from_params(t.category, t.shape_params, (scene.folder / "scene.json").string());
    if (t.hinge)
      o.joint =
          make_world_joint(*t.hinge, t.world_from_object, (scene.folder / "scene.json").string());
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace tasc
