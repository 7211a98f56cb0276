#include "tasc/robot/joint_limits.hpp"

#include <algorithm>
#include <cmath>

namespace tasc {

bool within_limits(const JointLimits& limits, const Vector7d& q, double tol_rad) {
  if (!q.allFinite()) return false;
  for (int i = 0; i < kFr3Joints; ++i) {
    if (q(i) < limits.q_min_rad(i) - tol_rad || q(i) > limits.q_max_rad(i) + tol_rad) return false;
  }
  return true;
}

SpeedBounds speed_bounds(const JointLimits& limits, const Vector7d& q) {
  SpeedBounds b;
  for (int i = 0; i < kFr3Joints; ++i) {
    const double vmax = limits.qdot_max_rad_s(i);
    if (!limits.position_dependent_speed) {
      b.lower_rad_s(i) = -vmax;
      b.upper_rad_s(i) = vmax;
      continue;
    }
    const double off = limits.qdot_offset_rad_s(i), dec = limits.qddot_dec_rad_s2(i);
    const double to_max = std::sqrt(std::max(0.0, 2.0 * dec * (limits.q_max_rad(i) - q(i))));
    const double to_min = std::sqrt(std::max(0.0, 2.0 * dec * (q(i) - limits.q_min_rad(i))));
    b.upper_rad_s(i) = std::min(vmax, std::max(0.0, -off + to_max));
    b.lower_rad_s(i) = -std::min(vmax, std::max(0.0, -off + to_min));
  }
  return b;
}

Vector7d clamp_to_limits(const JointLimits& limits, const Vector7d& q) {
  return q.cwiseMax(limits.q_min_rad).cwiseMin(limits.q_max_rad);
}

}  // namespace tasc
