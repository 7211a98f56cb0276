#pragma once
// The assistive rotation (TASC paper Sec. III-D): an angular velocity that turns the end
// effector along the geodesic (slerp direction) from its current orientation toward a target
// orientation, blended with the user's command as [u_t, u_r + u_a]. Translation is never
// assisted, so the user's translation stays an unbiased signal of intent.
//   e = log(R_target R_current^T)   (rotation vector, world frame)
//   w = 0                                   when |e| < dead_band_rad
//   w = K(|e|) e,  K(x) = gain_max / (1 + gain_offset exp(-gain_rate x))   (the authors' schedule)
//   |w| clipped to max_speed_radps (FR3 Cartesian rotation limit 2.5 rad/s by default)
//   optionally scaled by the belief's confidence in the goal (p of the argmax)
// Applied only on ticks where the user gives input (as the authors do), unless configured.
#include <Eigen/Core>

#include "tasc/geometry/pose.hpp"

namespace tasc {

struct RotationAssistOptions {
  double gain_max = 20.0;
  double gain_offset = 3.0;
  double gain_rate = 2.5;  // 1/rad
  double dead_band_rad = 0.05;
  double max_speed_radps = 2.5;  // FR3 Cartesian rotational velocity limit
  bool scale_by_confidence = false;
  bool only_with_user_input = true;

  double gain(double angle_rad) const;  // K(x)
};

// World-frame angular velocity (rad/s) toward R_target. `confidence` in [0, 1] is used only with
// scale_by_confidence.
Eigen::Vector3d rotation_assist(const Eigen::Matrix3d& R_current, const Eigen::Matrix3d& R_target,
                                bool user_input, double confidence,
                                const RotationAssistOptions& options = {});

// [u_t; u_r + u_a]: the executed twist (world frame). u_t passes through untouched.
Vector6d blend_command(const Eigen::Vector3d& user_lin_mps, const Eigen::Vector3d& user_rot_radps,
                       const Eigen::Vector3d& assist_rot_radps);

}  // namespace tasc
