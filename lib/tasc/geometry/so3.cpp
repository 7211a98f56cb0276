#include "tasc/geometry/so3.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace tasc {

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return W;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& W) {
  return 0.5 * Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1));
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a, b;  // R = I + a hat(w) + b hat(w)^2
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Eigen::Matrix3d W = hat(w);
  return Eigen::Matrix3d::Identity() + a * W + b * W * W;
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  // Via the quaternion: 2 atan2(|v|, w) is accurate over the whole range of angles.
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // first order; exact enough below 1e-12
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

double geodesic_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  return so3_log(R_a.transpose() * R_b).norm();
}

double geodesic_angle(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b) {
  const Eigen::Quaterniond d = q_a.normalized().conjugate() * q_b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Eigen::Matrix3d slerp(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b, double t) {
  return R_a * so3_exp(t * so3_log(R_a.transpose() * R_b));
}

Eigen::Quaterniond slerp(const Eigen::Quaterniond& q_a, const Eigen::Quaterniond& q_b, double t) {
  return Eigen::Quaterniond(
      slerp(q_a.normalized().toRotationMatrix(), q_b.normalized().toRotationMatrix(), t));
}

bool is_rotation(const Eigen::Matrix3d& R, double tol) {
  if (!R.allFinite()) return false;
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return ortho <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

Eigen::Matrix3d project_to_so3(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Quaterniond quaternion_from_wxyz(const Eigen::Vector4d& wxyz) {
  return Eigen::Quaterniond(wxyz(0), wxyz(1), wxyz(2), wxyz(3)).normalized();
}

Eigen::Vector4d quaternion_to_wxyz(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

}  // namespace tasc
