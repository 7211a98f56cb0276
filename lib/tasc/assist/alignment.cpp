#include "tasc/assist/alignment.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

#include "tasc/geometry/so3.hpp"

namespace tasc {

namespace {

void check_terms(const std::vector<AlignmentTerm>& terms) {
  for (const auto& t : terms) {
    if (!(t.a.norm() > 1e-12) || !(t.b.norm() > 1e-12) || !t.a.allFinite() || !t.b.allFinite()) {
      throw std::invalid_argument("alignment: zero-length or non-finite axis");
    }
    if (t.sign != 1 && t.sign != -1) throw std::invalid_argument("alignment: sign must be +-1");
    if (!(t.weight > 0.0) || !std::isfinite(t.weight)) {
      throw std::invalid_argument("alignment: weight must be positive");
    }
  }
}

// Among rotations R(phi) = Rot(axis, phi) * R0 (all of which map the constrained direction the
// same way), the one closest to `reference`: maximise trace(R(phi) reference^T) in closed form.
Eigen::Matrix3d closest_about_axis(const Eigen::Vector3d& axis, const Eigen::Matrix3d& R0,
                                   const Eigen::Matrix3d& reference) {
  const Eigen::Matrix3d M = R0 * reference.transpose();
  // trace(Rot(k, phi) M) = c + cos(phi) (tr M - k^T M k) + sin(phi) tr(hat(k) M)
  const double cos_coeff = M.trace() - axis.dot(M * axis);
  const double sin_coeff = (hat(axis) * M).trace();
  const double phi = std::atan2(sin_coeff, cos_coeff);
  return Eigen::AngleAxisd(phi, axis).toRotationMatrix() * R0;
}

void fill_residuals(const std::vector<AlignmentTerm>& terms, const Eigen::Matrix3d& reference,
                    AlignmentResult& r) {
  r.residuals.clear();
  for (const auto& t : terms) {
    r.residuals.push_back((r.rotation * t.a.normalized() - t.sign * t.b.normalized()).norm());
  }
  r.angle_from_reference_rad = geodesic_angle(reference, r.rotation);
}

}  // namespace

AlignmentResult solve_alignment(const std::vector<AlignmentTerm>& terms,
                                const Eigen::Matrix3d& reference) {
  check_terms(terms);
  AlignmentResult result;
  // Attitude profile matrix: R* maximises trace(R^T B).
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  for (const auto& t : terms)
    B += t.weight * (t.sign * t.b.normalized()) * t.a.normalized().transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  const double scale = terms.empty() ? 0.0 : sv(0);
  if (scale < 1e-12) {
    result.rotation = reference;
    result.degenerate = true;
    result.unconstrained = true;
    fill_residuals(terms, reference, result);
    return result;
  }
  if (sv(1) < 1e-9 * scale) {
    // Rank one: only direction v1 -> u1 is fixed; free rotation about u1.
    const Eigen::Vector3d u1 = svd.matrixU().col(0), v1 = svd.matrixV().col(0);
    const Eigen::Matrix3d R0 = Eigen::Quaterniond::FromTwoVectors(v1, u1).toRotationMatrix();
    result.rotation = closest_about_axis(u1, R0, reference);
    result.degenerate = true;
  } else {
    const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
    Eigen::Vector3d d(1.0, 1.0, (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
    result.rotation = U * d.asDiagonal() * V.transpose();
  }
  result.rotation = project_to_so3(result.rotation);
  fill_residuals(terms, reference, result);
  return result;
}

}  // namespace tasc
