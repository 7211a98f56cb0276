#pragma once
// Full-pose inverse kinematics of the FR3 with joint bounds: the joint configuration, inside the
// model's active limit set, whose TCP pose equals a target. Solved as bounded nonlinear least
// squares (Ceres, trust region) from several seeds; "unreachable" is a result, not an exception.
#include <cstdint>
#include <string>

#include "tasc/geometry/pose.hpp"
#include "tasc/robot/fr3_model.hpp"

namespace tasc {

struct InverseKinematicsOptions {
  // A solution is "reachable" when both errors are at most these (after clamping q to the limits
  // and recomputing forward kinematics).
  double position_tolerance_m = 1e-6;
  double rotation_tolerance_rad = 1e-5;
  // Seeds, in order: the caller's seed (clamped into the limits), the home configuration, then
  // random in-limit configurations from Rng(random_seed). Stops at the first reachable one.
  int max_seeds = 64;
  std::uint64_t random_seed = 1;
  // Per-seed solver budget.
  int max_iterations = 100;
  // The rotation residual (rad) is multiplied by this length (m) so that both parts weigh alike.
  double rotation_weight_m = 0.3;
  // Nearest to the seed: a redundant arm reaches a pose along a one-parameter self-motion, and
  // multi-start finds several branches. When set, seeds are tried until nearest_solutions
  // reachable ones are found (or max_seeds), and the one nearest the caller's seed (Euclidean,
  // joint space) is returned; each attempt is first solved with an extra residual
  // seed_pull_weight_m * (q - q_seed), which slides the solution along the self-motion toward the
  // seed, then polished without it.
  bool nearest_to_seed = false;
  int nearest_solutions = 4;
  double seed_pull_weight_m = 0.01;

  void validate() const;  // InputError("InverseKinematicsOptions", field, ...)
};

struct InverseKinematicsResult {
  bool reachable = false;
  Vector7d q_rad = Vector7d::Zero();  // best found (smallest error), always inside the limits
  double position_error_m = 0.0;      // |p_tcp(q) - p_target|
  double rotation_error_rad = 0.0;    // geodesic angle between R_tcp(q) and R_target
  int seeds_tried = 0;
  int solutions_found = 0;  // reachable attempts among those tried
  int iterations = 0;       // solver iterations summed over the seeds tried
  std::string termination;  // Ceres termination of the returned attempt, e.g. "CONVERGENCE"
};

// base_from_tcp_target: target TCP pose in the base frame (rotation must be orthonormal; a
// non-finite or non-rigid target throws InputError("ik", "target", ...)).
InverseKinematicsResult solve_inverse_kinematics(const Fr3Model& model,
                                                 const Pose& base_from_tcp_target,
                                                 const Vector7d& q_seed_rad,
                                                 const InverseKinematicsOptions& options = {});

}  // namespace tasc
