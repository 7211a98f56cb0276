#include "tasc/robot/kinematics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cassert>
#include <cmath>

namespace tasc {

namespace {

// parent_from_child = RotX(alpha) TransX(a) RotZ(q) TransZ(d), written out (Craig 3.6).
inline Pose dh_transform(const DhRow& r, double q) {
  const double cq = std::cos(q), sq = std::sin(q);
  const double ca = r.cos_alpha, sa = r.sin_alpha;
  Pose T;
  T.matrix() << cq, -sq, 0.0, r.a_m,       //
      sq * ca, cq * ca, -sa, -sa * r.d_m,  //
      sq * sa, cq * sa, ca, ca * r.d_m,    //
      0.0, 0.0, 0.0, 1.0;
  return T;
}

}  // namespace

const Pose& forward_kinematics(const Fr3Model& model, const Vector7d& q, Fr3Data& data) {
  assert(q.allFinite());
  Pose base_from_prev = Pose::Identity();
  for (int i = 0; i < kFr3Joints; ++i) {
    base_from_prev = base_from_prev * dh_transform(model.joints[static_cast<std::size_t>(i)], q(i));
    data.base_from_frame[static_cast<std::size_t>(i)] = base_from_prev;
  }
  const auto flange = static_cast<std::size_t>(Fr3Frame::kFlange);
  const auto hand = static_cast<std::size_t>(Fr3Frame::kHand);
  const auto tcp = static_cast<std::size_t>(Fr3Frame::kTcp);
  data.base_from_frame[flange] = base_from_prev * dh_transform(model.flange, 0.0);
  data.base_from_frame[hand] = data.base_from_frame[flange] * model.flange_from_hand;
  data.base_from_frame[tcp] = data.base_from_frame[hand] * model.hand_from_tcp;
  return data.base_from_frame[tcp];
}

const Jacobian6x7& compute_tcp_jacobian(const Fr3Model& model, const Vector7d& q, Fr3Data& data) {
  const Eigen::Vector3d p_tcp = forward_kinematics(model, q, data).translation();
  for (int i = 0; i < kFr3Joints; ++i) {
    const Pose& base_from_joint = data.base_from_frame[static_cast<std::size_t>(i)];
    const Eigen::Vector3d z = base_from_joint.linear().col(2);
    data.tcp_jacobian.block<3, 1>(0, i) = z.cross(p_tcp - base_from_joint.translation());
    data.tcp_jacobian.block<3, 1>(3, i) = z;
  }
  return data.tcp_jacobian;
}

double manipulability(const Jacobian6x7& J) {
  const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
  // J J^T is positive semidefinite; the determinant only goes (slightly) negative by rounding.
  const double det = JJt.determinant();
  return det > 0.0 ? std::sqrt(det) : 0.0;
}

double manipulability(const Fr3Model& model, const Vector7d& q, Fr3Data& data) {
  return manipulability(compute_tcp_jacobian(model, q, data));
}

}  // namespace tasc
