#include "tasc/sim/limit_guard.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "tasc/robot/joint_limits.hpp"

namespace tasc {

void guard_joint_command(const JointLimits& limits, const Vector7d& q_from_rad,
                         const Vector7d& qdot_rad_s, const Vector7d& q_to_rad, double tol) {
  const SpeedBounds bounds = speed_bounds(limits, q_from_rad);
  for (int i = 0; i < kFr3Joints; ++i) {
    const auto fail = [&](const char* what, double value, double lo, double hi) {
      std::ostringstream os;
      os << "limit guard: joint " << (i + 1) << " " << what << " " << value << " outside [" << lo
         << ", " << hi << "] (" << limit_set_name(limits.set)
         << " limits); this is a bug in the replay path";
      throw std::logic_error(os.str());
    };
    if (!std::isfinite(q_to_rad[i]) || !std::isfinite(qdot_rad_s[i]))
      fail("command is not finite:", q_to_rad[i], limits.q_min_rad[i], limits.q_max_rad[i]);
    if (q_to_rad[i] < limits.q_min_rad[i] - tol || q_to_rad[i] > limits.q_max_rad[i] + tol)
      fail("position", q_to_rad[i], limits.q_min_rad[i], limits.q_max_rad[i]);
    if (qdot_rad_s[i] < bounds.lower_rad_s[i] - tol || qdot_rad_s[i] > bounds.upper_rad_s[i] + tol)
      fail("velocity", qdot_rad_s[i], bounds.lower_rad_s[i], bounds.upper_rad_s[i]);
  }
}

}  // namespace tasc
