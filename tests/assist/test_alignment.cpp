#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "tasc/assist/alignment.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

Vector3d random_unit(tasc::Rng& r) {
  return Vector3d(r.normal(), r.normal(), r.normal()).normalized();
}
Matrix3d random_rotation(tasc::Rng& r) {
  return tasc::so3_exp(r.uniform(0.0, M_PI) * random_unit(r));
}

// Davenport's q-method, an independent solution of Wahba's problem: R* is the rotation of the
// unit quaternion (v, w) maximising [v; w]^T K [v; w] (derivation in the test's comments:
// tr(R^T B) = (w^2 - v.v) sigma + v^T S v + 2 w v.z for the active rotation of (w, v)).
Matrix3d q_method(const std::vector<tasc::AlignmentTerm>& terms) {
  Matrix3d B = Matrix3d::Zero();
  Vector3d z = Vector3d::Zero();
  for (const auto& t : terms) {
    const Vector3d a = t.a.normalized(), bp = t.sign * t.b.normalized();
    B += t.weight * bp * a.transpose();
    z += t.weight * a.cross(bp);
  }
  const double sigma = B.trace();
  Eigen::Matrix4d K;
  K.topLeftCorner<3, 3>() = B + B.transpose() - sigma * Matrix3d::Identity();
  K.topRightCorner<3, 1>() = z;
  K.bottomLeftCorner<1, 3>() = z.transpose();
  K(3, 3) = sigma;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(K);
  const Eigen::Vector4d q = es.eigenvectors().col(3);  // largest eigenvalue last
  return Eigen::Quaterniond(q(3), q(0), q(1), q(2)).normalized().toRotationMatrix();
}

// 2-3 distinct axes of a random object frame (object axes are orthonormal), random signs.
std::vector<tasc::AlignmentTerm> consistent_terms(tasc::Rng& r, const Matrix3d& R_true, int n) {
  const Matrix3d A = random_rotation(r);
  std::vector<tasc::AlignmentTerm> terms;
  const int first = static_cast<int>(r.uniform_int(0, 2));
  for (int k = 0; k < n; ++k) {
    tasc::AlignmentTerm t;
    t.a = A.col((first + k) % 3);
    t.sign = r.bernoulli(0.5) ? 1 : -1;
    t.b = t.sign * (R_true * t.a);  // so that R_true a = s b
    terms.push_back(t);
  }
  return terms;
}

}  // namespace

TEST(Alignment, ConsistentConstraintsSatisfiedExactly) {
  tasc::Rng r(11);
  for (int trial = 0; trial < 1000; ++trial) {
    const Matrix3d R_true = random_rotation(r);
    const auto terms = consistent_terms(r, R_true, 2 + trial % 2);
    const auto res = tasc::solve_alignment(terms);
    EXPECT_FALSE(res.degenerate);
    EXPECT_LT(tasc::geodesic_angle(res.rotation, R_true), 1e-9);
    EXPECT_LT(tasc::geodesic_angle(res.rotation, q_method(terms)), 1e-9);
    for (std::size_t i = 0; i < terms.size(); ++i) {
      EXPECT_LT((res.rotation * terms[i].a - terms[i].sign * terms[i].b).norm(), 1e-12);
      EXPECT_LT(res.residuals[i], 1e-12);
    }
  }
}

TEST(Alignment, InconsistentWeightedConstraintsMatchQMethod) {
  tasc::Rng r(12);
  for (int trial = 0; trial < 1000; ++trial) {
    std::vector<tasc::AlignmentTerm> terms;
    const int n = 2 + trial % 2;
    for (int k = 0; k < n; ++k) {
      tasc::AlignmentTerm t;
      t.a = random_unit(r);
      t.b = random_unit(r);
      t.sign = r.bernoulli(0.5) ? 1 : -1;
      t.weight = r.uniform(0.2, 3.0);
      terms.push_back(t);
    }
    const auto res = tasc::solve_alignment(terms);
    ASSERT_TRUE(tasc::is_rotation(res.rotation, 1e-12));
    EXPECT_LT(tasc::geodesic_angle(res.rotation, q_method(terms)), 1e-9) << "trial " << trial;
  }
}

TEST(Alignment, SingleConstraintIsTheMinimalRotation) {
  tasc::Rng r(13);
  for (int trial = 0; trial < 500; ++trial) {
    tasc::AlignmentTerm t;
    t.a = random_unit(r);
    t.b = random_unit(r);
    t.sign = r.bernoulli(0.5) ? 1 : -1;
    const auto res = tasc::solve_alignment({t});
    EXPECT_TRUE(res.degenerate);
    const Matrix3d minimal =
        Eigen::Quaterniond::FromTwoVectors(t.a, t.sign * t.b).toRotationMatrix();
    EXPECT_LT(tasc::geodesic_angle(res.rotation, minimal), 1e-9);
    EXPECT_LT(res.residuals[0], 1e-12);
    // The minimal rotation's angle is the angle between a and s b.
    EXPECT_NEAR(res.angle_from_reference_rad,
                std::acos(std::clamp(t.a.dot(t.sign * t.b), -1.0, 1.0)), 1e-7);
  }
}

TEST(Alignment, DegenerateFamilyPicksMemberClosestToReference) {
  // Brute force over the one-parameter family Rot(b', phi) * R0 against the closed form.
  tasc::Rng r(14);
  for (int trial = 0; trial < 20; ++trial) {
    tasc::AlignmentTerm t;
    t.a = random_unit(r);
    t.b = random_unit(r);
    const Matrix3d reference = random_rotation(r);
    const auto res = tasc::solve_alignment({t}, reference);
    const Vector3d bp = t.b.normalized();
    const Matrix3d R0 = Eigen::Quaterniond::FromTwoVectors(t.a, bp).toRotationMatrix();
    double best = 1e9;
    for (int k = 0; k < 50000; ++k) {
      const double phi = 2.0 * M_PI * k / 50000.0;
      best = std::min(best, tasc::geodesic_angle(Eigen::AngleAxisd(phi, bp).toRotationMatrix() * R0,
                                                 reference));
    }
    EXPECT_LT((res.rotation * t.a - bp).norm(), 1e-12);
    EXPECT_NEAR(res.angle_from_reference_rad, best, 1e-6);
    EXPECT_LE(res.angle_from_reference_rad, best + 1e-12);
  }
}

TEST(Alignment, ParallelActorAxesAreDegenerate) {
  tasc::AlignmentTerm t1, t2;
  t1.a = Vector3d::UnitZ();
  t1.b = Vector3d::UnitX();
  t2.a = -Vector3d::UnitZ();
  t2.b = Vector3d::UnitX();
  t2.sign = -1;  // the same constraint written with the opposite axis direction
  const auto res = tasc::solve_alignment({t1, t2});
  EXPECT_TRUE(res.degenerate);
  EXPECT_LT((res.rotation * Vector3d::UnitZ() - Vector3d::UnitX()).norm(), 1e-12);
  // minimal: a quarter turn about y
  EXPECT_NEAR(res.angle_from_reference_rad, M_PI / 2, 1e-12);
}

TEST(Alignment, NoTermsIsUnconstrained) {
  const Matrix3d ref = tasc::so3_exp(Vector3d(0.1, 0.2, 0.3));
  const auto res = tasc::solve_alignment({}, ref);
  EXPECT_TRUE(res.unconstrained);
  EXPECT_LT(tasc::geodesic_angle(res.rotation, ref), 1e-15);
}

TEST(Alignment, AuthorsMarkerMugConstraintInsertsTipDown) {
  // marker->mug insert [[0, 2, 1]]: marker axis 0 aligned with the mug's up axis. A marker lying
  // along world x and a mug standing upright: R* turns the marker's axis 0 to point up.
  tasc::AlignmentTerm t;
  t.a = Vector3d::UnitX();
  t.b = Vector3d::UnitZ();
  const auto res = tasc::solve_alignment({t});
  EXPECT_LT((res.rotation * Vector3d::UnitX() - Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(Alignment, InvalidTermsAreProgrammingErrors) {
  tasc::AlignmentTerm t;
  t.a = Vector3d::Zero();
  EXPECT_THROW(tasc::solve_alignment({t}), std::invalid_argument);
  t.a = Vector3d::UnitX();
  t.sign = 0;
  EXPECT_THROW(tasc::solve_alignment({t}), std::invalid_argument);
  t.sign = 1;
  t.weight = 0.0;
  EXPECT_THROW(tasc::solve_alignment({t}), std::invalid_argument);
}

TEST(AlignmentRobust, NoLossAgreesWithClosedForm) {
  tasc::Rng r(15);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<tasc::AlignmentTerm> terms;
    for (int k = 0; k < 3; ++k) {
      tasc::AlignmentTerm t;
      t.a = random_unit(r);
      t.b = random_unit(r);
      t.weight = r.uniform(0.5, 2.0);
      terms.push_back(t);
    }
    tasc::RobustAlignmentOptions o;
    o.loss = tasc::RobustLoss::kNone;
    const auto robust = tasc::solve_alignment_robust(terms, o);
    EXPECT_LT(tasc::geodesic_angle(robust.rotation, tasc::solve_alignment(terms).rotation), 1e-6);
  }
}

TEST(AlignmentRobust, CauchyDownWeightsOneWrongConstraint) {
  // Three consistent constraints (all three axes) plus one wrong one: the robust solve stays
  // closer to the truth than the least-squares one.
  tasc::Rng r(16);
  int robust_better = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Matrix3d R_true = random_rotation(r);
    auto terms = consistent_terms(r, R_true, 3);
    tasc::AlignmentTerm wrong;
    wrong.a = terms[0].a;
    wrong.b = random_unit(r);
    terms.push_back(wrong);
    const double ls = tasc::geodesic_angle(tasc::solve_alignment(terms).rotation, R_true);
    const double rb = tasc::geodesic_angle(tasc::solve_alignment_robust(terms).rotation, R_true);
    robust_better += rb < ls;
  }
  EXPECT_GE(robust_better, 45);
}
