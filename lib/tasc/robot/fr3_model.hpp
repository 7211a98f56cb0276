#pragma once
// The Franka Research 3 (FR3) as a read-only model plus a preallocated workspace, Pinocchio style:
// `Fr3Model` holds the constants (modified DH chain, flange/hand/TCP offsets, one joint-limit set),
// `Fr3Data` holds everything an algorithm writes, and algorithms are free functions taking
// (model, q, data). Numbers come from /work/shared/reference/fr3.md (Franka's published figures).
//
// Frames: "base" is the robot base (link 0). Joint frame i (1..7) rotates about its own z axis by
// q_i. flange = frame 8 (no joint); hand = flange rotated -pi/4 about z; tcp = hand + 0.1034 m
// along z (between the fingertips). All positions in m, angles in rad, speeds in rad/s.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

#include "tasc/geometry/pose.hpp"

namespace tasc {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Jacobian6x7 = Eigen::Matrix<double, 6, 7>;

inline constexpr int kFr3Joints = 7;

// Which joint-limit set the model enforces. kHardware: the FR3 datasheet limits with the
// position-dependent speed limit; kConservative: Franka's "rectangular" planning set (narrower
// ranges, constant speed limits). Every output records the set it used.
enum class LimitSet { kHardware, kConservative };

// The default everywhere (library and CLI): Franka suggests the conservative set for planning,
// and it keeps a margin from the hardware reflexes.
inline constexpr LimitSet kDefaultLimitSet = LimitSet::kConservative;

// Stable names: "hardware", "conservative".
const char* limit_set_name(LimitSet set);
// Inverse of limit_set_name. Throws UsageError(argument, ...) listing the valid names.
LimitSet parse_limit_set(const std::string& name, const std::string& argument = "--limits");

struct JointLimits {
  LimitSet set = kDefaultLimitSet;
  Vector7d q_min_rad = Vector7d::Zero();
  Vector7d q_max_rad = Vector7d::Zero();
  Vector7d qdot_max_rad_s = Vector7d::Zero();
  // Position-dependent speed limit (hardware set only): near q_max the admissible speed toward the
  // limit is min(qdot_max, max(0, -qdot_offset + sqrt(2 qddot_dec (q_max - q)))), same toward
  // q_min.
  bool position_dependent_speed = false;
  Vector7d qdot_offset_rad_s = Vector7d::Zero();
  Vector7d qddot_dec_rad_s2 = Vector7d::Zero();
};

JointLimits fr3_joint_limits(LimitSet set);

// One modified (Craig) DH row: frame_{i-1}_from_frame_i = RotX(alpha) TransX(a) RotZ(q) TransZ(d).
struct DhRow {
  double a_m = 0.0;
  double d_m = 0.0;
  double alpha_rad = 0.0;
  // Cached cos/sin of alpha (exact 0/±1 for the FR3's multiples of pi/2).
  double cos_alpha = 1.0;
  double sin_alpha = 0.0;
};

struct Fr3Model {
  std::array<DhRow, kFr3Joints> joints;  // rows for joints 1..7
  DhRow flange;                          // row 8, no joint (q = 0)
  Pose flange_from_hand = Pose::Identity();
  Pose hand_from_tcp = Pose::Identity();
  JointLimits limits;
  // The usual home configuration [0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4]; inside both limit sets.
  Vector7d q_home_rad = Vector7d::Zero();
};

// The FR3 with the Franka Hand, enforcing the given limit set.
Fr3Model make_fr3_model(LimitSet set = kDefaultLimitSet);

// Frames computed by forward_kinematics, index into Fr3Data::base_from_frame.
enum class Fr3Frame : int {
  kJoint1 = 0,
  kJoint2,
  kJoint3,
  kJoint4,
  kJoint5,
  kJoint6,
  kJoint7,
  kFlange = 7,
  kHand = 8,
  kTcp = 9,
};
inline constexpr int kFr3Frames = 10;

// Workspace written by the algorithms. Values are those of the last q passed in.
struct Fr3Data {
  std::array<Pose, kFr3Frames> base_from_frame;    // base_from_joint1 ... base_from_tcp
  Jacobian6x7 tcp_jacobian = Jacobian6x7::Zero();  // [linear; angular], base frame, at the TCP

  Fr3Data() { base_from_frame.fill(Pose::Identity()); }
  const Pose& base_from(Fr3Frame f) const { return base_from_frame[static_cast<int>(f)]; }
  const Pose& base_from_tcp() const { return base_from(Fr3Frame::kTcp); }
};

}  // namespace tasc
