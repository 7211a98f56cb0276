#include "tasc/robot/fr3_model.hpp"

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"

namespace tasc {

namespace {

DhRow dh(double a_m, double d_m, double alpha_rad) {
  DhRow r;
  r.a_m = a_m;
  r.d_m = d_m;
  r.alpha_rad = alpha_rad;
  // Exact values for multiples of pi/2, so that e.g. the home TCP rotation is exactly diag(1,-1,-1)
  // up to the joint angles' own rounding (cos(pi/2) would otherwise be 6e-17).
  const double quarter_turns = alpha_rad / (kPi / 2.0);
  const double rounded = std::round(quarter_turns);
  if (std::abs(quarter_turns - rounded) < 1e-12) {
    const int k = ((static_cast<int>(rounded) % 4) + 4) % 4;
    const double c[4] = {1.0, 0.0, -1.0, 0.0};
    const double s[4] = {0.0, 1.0, 0.0, -1.0};
    r.cos_alpha = c[k];
    r.sin_alpha = s[k];
  } else {
    r.cos_alpha = std::cos(alpha_rad);
    r.sin_alpha = std::sin(alpha_rad);
  }
  return r;
}

Vector7d v7(double a, double b, double c, double d, double e, double f, double g) {
  Vector7d v;
  v << a, b, c, d, e, f, g;
  return v;
}

}  // namespace

const char* limit_set_name(LimitSet set) {
  switch (set) {
    case LimitSet::kHardware:
      return "hardware";
    case LimitSet::kConservative:
      return "conservative";
  }
  return "unknown";
}

LimitSet parse_limit_set(const std::string& name, const std::string& argument) {
  if (name == "hardware") return LimitSet::kHardware;
  if (name == "conservative") return LimitSet::kConservative;
  throw UsageError(argument, "expected 'hardware' or 'conservative', got '" + name + "'");
}

JointLimits fr3_joint_limits(LimitSet set) {
  JointLimits l;
  l.set = set;
  if (set == LimitSet::kHardware) {
    l.q_max_rad = v7(2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508);
    l.q_min_rad = v7(-2.9007, -1.8361, -2.9007, -3.0770, -2.8763, 0.4398, -3.0508);
    l.qdot_max_rad_s = v7(2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26);
    l.position_dependent_speed = true;
    l.qdot_offset_rad_s = v7(0.6599, 0.2517, 0.2000, 0.3533, 0.5757, 0.4878, 0.4628);
    l.qddot_dec_rad_s2 = v7(6.0, 2.585, 3.5, 4.0, 17.0, 5.5, 17.0);
  } else {
    l.q_max_rad = v7(2.3476, 1.5454, 2.4937, -0.4226, 2.5100, 4.2841, 2.7045);
    l.q_min_rad = v7(-2.3476, -1.5454, -2.4937, -2.7714, -2.5100, 0.7773, -2.7045);
    l.qdot_max_rad_s = v7(2.0, 1.0, 1.5, 1.25, 3.0, 1.5, 3.0);
    l.position_dependent_speed = false;
  }
  return l;
}

Fr3Model make_fr3_model(LimitSet set) {
  Fr3Model m;
  m.joints = {dh(0.0, 0.333, 0.0),        dh(0.0, 0.0, -kPi / 2.0),       dh(0.0, 0.316, kPi / 2.0),
              dh(0.0825, 0.0, kPi / 2.0), dh(-0.0825, 0.384, -kPi / 2.0), dh(0.0, 0.0, kPi / 2.0),
              dh(0.088, 0.0, kPi / 2.0)};
  m.flange = dh(0.0, 0.107, 0.0);
  m.flange_from_hand = Pose::Identity();
  m.flange_from_hand.linear() =
      Eigen::AngleAxisd(-kPi / 4.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.hand_from_tcp = Pose::Identity();
  m.hand_from_tcp.translation() = Eigen::Vector3d(0.0, 0.0, 0.1034);
  m.limits = fr3_joint_limits(set);
  m.q_home_rad = v7(0.0, -kPi / 4.0, 0.0, -3.0 * kPi / 4.0, 0.0, kPi / 2.0, kPi / 4.0);
  return m;
}

}  // namespace tasc
