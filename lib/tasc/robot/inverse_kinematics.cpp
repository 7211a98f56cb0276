#include "tasc/robot/inverse_kinematics.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <limits>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

namespace tasc {

namespace {

// Inverse of the left Jacobian of SO(3) at phi: if R(q) R_t^T = exp(phi), then
// d phi = J_l^{-1}(phi) w dt for the world-frame angular velocity w. Singular only at |phi| = pi.
Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d P = hat(phi);
  double c;  // coefficient of P^2
  if (theta < 1e-5) {
    c = 1.0 / 12.0 + theta * theta / 720.0;
  } else {
    c = 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  }
  return Eigen::Matrix3d::Identity() - 0.5 * P + c * P * P;
}

// Residual [p(q) - p_t; weight * log(R(q) R_t^T)] with its exact Jacobian from the geometric one.
class TcpPoseCost final : public ceres::SizedCostFunction<6, 7> {
 public:
  TcpPoseCost(const Fr3Model& model, const Pose& target, double rotation_weight_m)
      : model_(model), target_(target), w_(rotation_weight_m) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Vector7d> q(parameters[0]);
    const Jacobian6x7& J = compute_tcp_jacobian(model_, q, data_);
    const Pose& T = data_.base_from_tcp();
    const Eigen::Vector3d phi = so3_log(T.linear() * target_.linear().transpose());
    Eigen::Map<Vector6d> r(residuals);
    r.head<3>() = T.translation() - target_.translation();
    r.tail<3>() = w_ * phi;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      // Ceres wants row-major 6x7.
      Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> dr(jacobians[0]);
      dr.topRows<3>() = J.topRows<3>();
      dr.bottomRows<3>() = w_ * so3_left_jacobian_inverse(phi) * J.bottomRows<3>();
    }
    return r.allFinite();
  }

 private:
  const Fr3Model& model_;
  Pose target_;
  double w_;
  mutable Fr3Data data_;  // Ceres evaluates single-threaded here (num_threads = 1)
};

// Residual w (q - q_seed): pulls a solution along the self-motion toward the seed.
class SeedPullCost final : public ceres::SizedCostFunction<7, 7> {
 public:
  SeedPullCost(const Vector7d& seed, double weight) : seed_(seed), w_(weight) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Vector7d> q(parameters[0]);
    Eigen::Map<Vector7d> r(residuals);
    r = w_ * (q - seed_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 7, 7, Eigen::RowMajor>> dr(jacobians[0]);
      dr = w_ * Eigen::Matrix<double, 7, 7>::Identity();
    }
    return true;
  }

 private:
  Vector7d seed_;
  double w_;
};

struct Attempt {
  Vector7d q;
  double position_error_m;
  double rotation_error_rad;
  int iterations;
  std::string termination;
};

// One bounded solve of the pose residual from q (in place), plus the seed pull when pull_to is set.
ceres::Solver::Summary bounded_solve(const Fr3Model& model, const Pose& target,
                                     const InverseKinematicsOptions& options,
                                     const Vector7d* pull_to, Vector7d& q) {
  const JointLimits& lim = model.limits;
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(new TcpPoseCost(model, target, options.rotation_weight_m), nullptr,
                           q.data());
  if (pull_to != nullptr)
    problem.AddResidualBlock(new SeedPullCost(*pull_to, options.seed_pull_weight_m), nullptr,
                             q.data());
  for (int i = 0; i < kFr3Joints; ++i) {
    problem.SetParameterLowerBound(q.data(), i, lim.q_min_rad(i));
    problem.SetParameterUpperBound(q.data(), i, lim.q_max_rad(i));
  }
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;  // bounds are supported by the trust region only
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  // Zero-residual problem: let it run until the errors are far below the tolerances.
  so.function_tolerance = 1e-20;
  so.gradient_tolerance = 1e-20;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary;
}

// Ceres' bound handling is approximate: clamp and judge the clamped q ourselves.
Attempt judge(const Fr3Model& model, const Pose& target, const Vector7d& q, int iterations,
              const ceres::Solver::Summary& summary, Fr3Data& data) {
  Attempt a;
  a.q = clamp_to_limits(model.limits, q);
  const Pose& T = forward_kinematics(model, a.q, data);
  a.position_error_m = (T.translation() - target.translation()).norm();
  a.rotation_error_rad = geodesic_angle(T.linear(), target.linear());
  a.iterations = iterations;
  a.termination = ceres::TerminationTypeToString(summary.termination_type);
  return a;
}

bool within_tolerances(const Attempt& a, const InverseKinematicsOptions& options) {
  return a.position_error_m <= options.position_tolerance_m &&
         a.rotation_error_rad <= options.rotation_tolerance_rad;
}

// One attempt from a seed. With pull_to, a reachable solution is then slid toward pull_to
// (pulled solve, then polished without the pull); the slid one is kept when still reachable.
Attempt solve_from(const Fr3Model& model, const Pose& target, const Vector7d& seed,
                   const InverseKinematicsOptions& options, const Vector7d* pull_to,
                   Fr3Data& data) {
  const JointLimits& lim = model.limits;
  Vector7d q = clamp_to_limits(lim, seed);
  const ceres::Solver::Summary summary = bounded_solve(model, target, options, nullptr, q);
  const Attempt plain =
      judge(model, target, q, static_cast<int>(summary.iterations.size()), summary, data);
  if (pull_to == nullptr || !within_tolerances(plain, options)) return plain;
  Vector7d slid = plain.q;
  int iterations = plain.iterations;
  iterations +=
      static_cast<int>(bounded_solve(model, target, options, pull_to, slid).iterations.size());
  slid = clamp_to_limits(lim, slid);
  const ceres::Solver::Summary polish = bounded_solve(model, target, options, nullptr, slid);
  const Attempt a = judge(model, target, slid,
                          iterations + static_cast<int>(polish.iterations.size()), polish, data);
  return within_tolerances(a, options) ? a : plain;
}

}  // namespace

void InverseKinematicsOptions::validate() const {
  const char* s = "InverseKinematicsOptions";
  if (!(position_tolerance_m > 0.0) || !std::isfinite(position_tolerance_m))
    throw InputError(s, "position_tolerance_m", "expected a finite number > 0");
  if (!(rotation_tolerance_rad > 0.0) || !std::isfinite(rotation_tolerance_rad))
    throw InputError(s, "rotation_tolerance_rad", "expected a finite number > 0");
  if (max_seeds < 1) throw InputError(s, "max_seeds", "expected at least 1");
  if (nearest_solutions < 1) throw InputError(s, "nearest_solutions", "expected at least 1");
  if (max_iterations < 1) throw InputError(s, "max_iterations", "expected at least 1");
  if (!(rotation_weight_m > 0.0) || !std::isfinite(rotation_weight_m))
    throw InputError(s, "rotation_weight_m", "expected a finite number > 0");
  if (!(seed_pull_weight_m > 0.0) || !std::isfinite(seed_pull_weight_m))
    throw InputError(s, "seed_pull_weight_m", "expected a finite number > 0");
}

InverseKinematicsResult solve_inverse_kinematics(const Fr3Model& model, const Pose& target,
                                                 const Vector7d& q_seed_rad,
                                                 const InverseKinematicsOptions& options) {
  options.validate();
  if (!target.matrix().allFinite()) throw InputError("ik", "target", "pose has a non-finite entry");
  if (!is_rotation(target.linear(), 1e-6))
    throw InputError("ik", "target", "rotation is not orthonormal with determinant +1");
  if (!q_seed_rad.allFinite()) throw InputError("ik", "seed", "expected finite joint angles");

  const JointLimits& lim = model.limits;
  const Vector7d seed0 = clamp_to_limits(lim, q_seed_rad);
  Rng rng(options.random_seed);
  Fr3Data data;
  InverseKinematicsResult best;
  double best_score = std::numeric_limits<double>::infinity();
  for (int k = 0; k < options.max_seeds; ++k) {
    Vector7d seed;
    if (k == 0) {
      seed = q_seed_rad;
    } else if (k == 1) {
      seed = model.q_home_rad;
    } else {
      for (int i = 0; i < kFr3Joints; ++i)
        seed(i) = rng.uniform(lim.q_min_rad(i), lim.q_max_rad(i));
    }
    const Attempt a =
        solve_from(model, target, seed, options, options.nearest_to_seed ? &seed0 : nullptr, data);
    best.seeds_tried = k + 1;
    best.iterations += a.iterations;
    const bool reachable = within_tolerances(a, options);
    best.solutions_found += reachable ? 1 : 0;
    // Unreachable attempts compete on the error; a reachable one beats them all and, among
    // reachable ones (nearest_to_seed), the one nearest the seed wins.
    const double score = reachable && options.nearest_to_seed
                             ? -1.0 / (1.0 + (a.q - seed0).norm())
                             : a.position_error_m / options.position_tolerance_m +
                                   a.rotation_error_rad / options.rotation_tolerance_rad;
    if ((reachable && !best.reachable) || (reachable == best.reachable && score < best_score)) {
      best_score = score;
      best.reachable = reachable;
      best.q_rad = a.q;
      best.position_error_m = a.position_error_m;
      best.rotation_error_rad = a.rotation_error_rad;
      best.termination = a.termination;
    }
    if (reachable &&
        (!options.nearest_to_seed || best.solutions_found >= options.nearest_solutions))
      break;
  }
  return best;
}

}  // namespace tasc
