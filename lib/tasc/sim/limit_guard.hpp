#pragma once
// The one place in the replay path where every commanded joint motion is checked against the
// active FR3 limits (issue 8, "limit guard"). The differential IK is built never to exceed them;
// if it ever does, that is a bug, and the run stops loudly (std::logic_error, exit code 1) rather
// than producing a trial the real arm could not have executed.
#include <string>

#include "tasc/robot/fr3_model.hpp"

namespace tasc {

// Throws std::logic_error("limit guard: joint i ...") when q (the position the command leads
// to) is outside [q_min, q_max] or qdot is outside the admissible speeds at q_from, each with a
// tolerance of tol (rad, rad/s) for rounding, or when any value is not finite.
void guard_joint_command(const JointLimits& limits, const Vector7d& q_from_rad,
                         const Vector7d& qdot_rad_s, const Vector7d& q_to_rad, double tol = 1e-9);

}  // namespace tasc
