#include "tasc/assist/rotation_assist.hpp"

#include <algorithm>
#include <cmath>

#include "tasc/geometry/so3.hpp"

namespace tasc {

double RotationAssistOptions::gain(double x) const {
  return gain_max / (1.0 + gain_offset * std::exp(-gain_rate * x));
}

Eigen::Vector3d rotation_assist(const Eigen::Matrix3d& R_current, const Eigen::Matrix3d& R_target,
                                bool user_input, double confidence,
                                const RotationAssistOptions& o) {
  if (o.only_with_user_input && !user_input) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d e = so3_log(R_target * R_current.transpose());
  const double angle = e.norm();
  if (angle < o.dead_band_rad) return Eigen::Vector3d::Zero();
  Eigen::Vector3d w = o.gain(angle) * e;
  const double speed = w.norm();
  if (speed > o.max_speed_radps) w *= o.max_speed_radps / speed;
  if (o.scale_by_confidence) w *= std::clamp(confidence, 0.0, 1.0);
  return w;
}

Vector6d blend_command(const Eigen::Vector3d& u_t, const Eigen::Vector3d& u_r,
                       const Eigen::Vector3d& u_a) {
  Vector6d out;
  out << u_t, u_r + u_a;
  return out;
}

}  // namespace tasc
