// Robust alignment with Ceres. Kept apart from the closed form so that only this file pays for
// Ceres' headers. Quaternion parameters are in Eigen's storage order (x, y, z, w), hence
// EigenQuaternionManifold (QuaternionManifold would expect w first: a classic silent bug).
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>

#include "tasc/assist/alignment.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {

namespace {

struct AxisResidual {
  AxisResidual(const Eigen::Vector3d& a, const Eigen::Vector3d& sb, double sqrt_w)
      : a_(a), sb_(sb), sqrt_w_(sqrt_w) {}
  template <typename T>
  bool operator()(const T* q_xyzw, T* residual) const {
    const Eigen::Quaternion<T> q(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]);
    const Eigen::Matrix<T, 3, 1> ra = q * a_.cast<T>();
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_w_) * (ra[k] - T(sb_[k]));
    return true;
  }
  Eigen::Vector3d a_, sb_;
  double sqrt_w_;
};

}  // namespace

AlignmentResult solve_alignment_robust(const std::vector<AlignmentTerm>& terms,
                                       const RobustAlignmentOptions& options,
                                       const Eigen::Matrix3d& reference) {
  AlignmentResult start = solve_alignment(terms, reference);
  if (start.unconstrained || start.degenerate) return start;  // nothing for a robust loss to weigh
  Eigen::Quaterniond q(start.rotation);
  double params[4] = {q.x(), q.y(), q.z(), q.w()};
  ceres::Problem problem;
  for (const auto& t : terms) {
    ceres::LossFunction* loss = nullptr;  // kNone: plain least squares
    if (options.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(options.loss_scale);
    if (options.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AxisResidual, 3, 4>(new AxisResidual(
                                 t.a.normalized(), t.sign * t.b.normalized(), std::sqrt(t.weight))),
                             loss, params);
  }
  problem.SetManifold(params, new ceres::EigenQuaternionManifold);
  ceres::Solver::Options so;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  AlignmentResult result = start;
  result.rotation = project_to_so3(Eigen::Quaterniond(params[3], params[0], params[1], params[2])
                                       .normalized()
                                       .toRotationMatrix());
  result.residuals.clear();
  for (const auto& t : terms) {
    result.residuals.push_back(
        (result.rotation * t.a.normalized() - t.sign * t.b.normalized()).norm());
  }
  result.angle_from_reference_rad = geodesic_angle(reference, result.rotation);
  return result;
}

}  // namespace tasc
