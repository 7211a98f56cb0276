#pragma once
// The interaction-phase target rotation (TASC paper Sec. III-D): given axis constraints between
// the grasped object and the target, find the rotation R* (applied in the world frame to the
// grasped object) that minimises  sum_i w_i || R a_i - s_i b_i ||^2  over SO(3)  (Wahba's problem).
//   a_i: unit axis of the grasped (actor) object, world frame, as it is now
//   b_i: unit axis of the target object, world frame
//   s_i: +1 aligned, -1 anti-aligned
// The end effector follows because the object is rigid in the hand: R_eef* = R* R_eef.
// Note: the authors' code stores the inverse (target onto grasped); this solves R* a_i = s_i b_i.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tasc/core/formats.hpp"

namespace tasc {

struct AlignmentTerm {
  Eigen::Vector3d a = Eigen::Vector3d::UnitX();  // grasped object's axis (world), normalised inside
  Eigen::Vector3d b = Eigen::Vector3d::UnitX();  // target object's axis (world), normalised inside
  int sign = 1;                                  // +1 or -1
  double weight = 1.0;                           // > 0
};

struct AlignmentResult {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R*, world frame
  std::vector<double> residuals;  // || R* a_i - s_i b_i || per term (0 = satisfied); chord length
  double angle_from_reference_rad = 0.0;  // geodesic angle between R* and the reference
  // True when the terms leave a rotation free (one direction constrained: a single term, or all
  // a_i parallel); R* is then the member of the solution family closest to the reference.
  bool degenerate = false;
  bool unconstrained = false;  // no usable term at all: R* = reference
};

// Closed form (SVD with the determinant correction). `reference` is the preferred rotation when
// the solution is not unique (identity = "change the current orientation as little as
// possible"). Throws std::invalid_argument for a zero-length axis, a sign other than +-1 or a
// non-positive weight (callers validate input files earlier; this is a programming error).
AlignmentResult solve_alignment(const std::vector<AlignmentTerm>& terms,
                                const Eigen::Matrix3d& reference = Eigen::Matrix3d::Identity());

// The robust solver's loss on the per-term chord residual (Ceres's HuberLoss, CauchyLoss).
enum class RobustLoss { kNone, kHuber, kCauchy };
inline constexpr NameTable<RobustLoss, 3> kRobustLossNames = {
    {{RobustLoss::kNone, "none"}, {RobustLoss::kHuber, "huber"}, {RobustLoss::kCauchy, "cauchy"}}};
inline const char* to_string(RobustLoss l) { return detail::name_in(kRobustLossNames, l); }
inline std::optional<RobustLoss> robust_loss_from_string(std::string_view name) {
  return detail::value_in(kRobustLossNames, name);
}

struct RobustAlignmentOptions {
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale = 0.3;  // residual (chord length) where the loss starts to down-weight
  int max_iterations = 100;
};

// Iterative solve with a robust loss (Ceres, quaternion on its manifold), started from the closed
// form: useful when constraints conflict (one wrong VLM constraint is down-weighted instead of
// pulling the answer half-way). With loss "none" it agrees with solve_alignment.
AlignmentResult solve_alignment_robust(
    const std::vector<AlignmentTerm>& terms, const RobustAlignmentOptions& options = {},
    const Eigen::Matrix3d& reference = Eigen::Matrix3d::Identity());

}  // namespace tasc
