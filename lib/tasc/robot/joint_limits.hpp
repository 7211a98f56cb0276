#pragma once
// Joint-limit checks and the admissible joint speeds of the FR3 (rad, rad/s).
#include "tasc/robot/fr3_model.hpp"

namespace tasc {

// True when q_min - tol_rad <= q <= q_max + tol_rad for every joint, and q is finite.
bool within_limits(const JointLimits& limits, const Vector7d& q, double tol_rad = 0.0);
inline bool within_limits(const Fr3Model& model, const Vector7d& q, double tol_rad = 0.0) {
  return within_limits(model.limits, q, tol_rad);
}

// Admissible joint speeds at q: qdot_lower <= qdot <= qdot_upper, qdot_lower <= 0 <= qdot_upper.
// Hardware set: fr3.md's position-dependent limit,
//   upper_i = min(qdot_max_i, max(0, -qdot_offset_i + sqrt(max(0, 2 qddot_dec_i (q_max_i - q_i)))))
//   lower_i = -min(qdot_max_i, max(0, -qdot_offset_i + sqrt(max(0, 2 qddot_dec_i (q_i -
//   q_min_i)))))
// so the speed toward a limit shrinks to 0 before it is reached. Conservative set: the constant
// (rectangular) +-qdot_max. This is about speed only; keeping q + qdot dt inside [q_min, q_max]
// is the caller's job (differential_ik_step does both).
struct SpeedBounds {
  Vector7d lower_rad_s;
  Vector7d upper_rad_s;
};
SpeedBounds speed_bounds(const JointLimits& limits, const Vector7d& q);

// Clamps q into [q_min, q_max] element-wise.
Vector7d clamp_to_limits(const JointLimits& limits, const Vector7d& q);

}  // namespace tasc
