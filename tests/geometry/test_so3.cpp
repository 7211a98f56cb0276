#include <gtest/gtest.h>

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/geometry/so3.hpp"

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
Vector3d random_unit(tasc::Rng& r) {
  Vector3d v(r.normal(), r.normal(), r.normal());
  return v.normalized();
}
}  // namespace

TEST(So3, ExpMatchesEigenAngleAxis) {
  tasc::Rng r(3);
  for (int i = 0; i < 500; ++i) {
    const Vector3d axis = random_unit(r);
    const double angle = r.uniform(0.0, M_PI);
    const Matrix3d expected = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_LT((tasc::so3_exp(angle * axis) - expected).cwiseAbs().maxCoeff(), 1e-14);
  }
  // Tiny angles: compare with the second-order series computed by hand.
  const Vector3d w(1e-9, -2e-9, 3e-9);
  const Matrix3d series = Matrix3d::Identity() + tasc::hat(w) + 0.5 * tasc::hat(w) * tasc::hat(w);
  EXPECT_LT((tasc::so3_exp(w) - series).cwiseAbs().maxCoeff(), 1e-20);
}

TEST(So3, LogInvertsExpIncludingNearPi) {
  tasc::Rng r(4);
  for (int i = 0; i < 500; ++i) {
    const Vector3d axis = random_unit(r);
    double angle = r.uniform(0.0, M_PI - 1e-6);
    if (i % 5 == 0) angle = M_PI - r.uniform(1e-10, 1e-6);
    if (i % 7 == 0) angle = r.uniform(0.0, 1e-8);
    const Vector3d w = angle * axis;
    const Vector3d back = tasc::so3_log(tasc::so3_exp(w));
    EXPECT_LT((back - w).norm(), 1e-9) << "angle " << angle;
  }
}

TEST(So3, GeodesicAngleAgreesWithTraceFormula) {
  tasc::Rng r(5);
  for (int i = 0; i < 300; ++i) {
    const Matrix3d A = tasc::so3_exp(r.uniform(0, 3.0) * random_unit(r));
    const Matrix3d B = tasc::so3_exp(r.uniform(0, 3.0) * random_unit(r));
    const double trace_angle =
        std::acos(std::clamp(((A.transpose() * B).trace() - 1.0) / 2.0, -1.0, 1.0));
    EXPECT_NEAR(tasc::geodesic_angle(A, B), trace_angle, 1e-7);
    EXPECT_NEAR(tasc::geodesic_angle(Eigen::Quaterniond(A), Eigen::Quaterniond(B)), trace_angle,
                1e-7);
  }
}

TEST(So3, SlerpMatchesEigenSlerp) {
  tasc::Rng r(6);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Quaterniond a(tasc::so3_exp(r.uniform(0, 3.0) * random_unit(r)));
    const Eigen::Quaterniond b(tasc::so3_exp(r.uniform(0, 3.0) * random_unit(r)));
    const double t = r.uniform();
    const Eigen::Quaterniond ours = tasc::slerp(a, b, t);
    const Eigen::Quaterniond eig = a.slerp(t, b);
    EXPECT_LT(tasc::geodesic_angle(ours, eig), 1e-7);
    // constant speed: angle(a, slerp) = t * angle(a, b)
    EXPECT_NEAR(tasc::geodesic_angle(a, ours), t * tasc::geodesic_angle(a, b), 1e-7);
  }
}

TEST(So3, ProjectionAndChecks) {
  tasc::Rng r(8);
  const Matrix3d R = tasc::so3_exp(Vector3d(0.3, -1.2, 0.7));
  EXPECT_TRUE(tasc::is_rotation(R));
  Matrix3d noisy = R;
  noisy(0, 1) += 1e-3;
  EXPECT_FALSE(tasc::is_rotation(noisy));
  EXPECT_TRUE(tasc::is_rotation(tasc::project_to_so3(noisy), 1e-12));
  EXPECT_LT(tasc::geodesic_angle(tasc::project_to_so3(noisy), R), 2e-3);
  Matrix3d reflection = R;
  reflection.col(2) *= -1.0;
  EXPECT_FALSE(tasc::is_rotation(reflection));
  EXPECT_GT(tasc::project_to_so3(reflection).determinant(), 0.0);
}

TEST(So3, QuaternionWxyzOrder) {
  const Eigen::Quaterniond q =
      tasc::quaternion_from_wxyz(Eigen::Vector4d(0, 1, 0, 0));  // 180 about x
  EXPECT_LT((q.toRotationMatrix() - Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()).norm(),
            1e-15);
  const Eigen::Vector4d back = tasc::quaternion_to_wxyz(Eigen::Quaterniond(-0.5, -0.5, -0.5, -0.5));
  EXPECT_DOUBLE_EQ(back(0), 0.5);  // sign normalised to w >= 0
}

TEST(Pose, ValidationNamesTheProblem) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = tasc::so3_exp(Vector3d(0.1, 0.2, 0.3));
  M.topRightCorner<3, 1>() = Vector3d(1, 2, 3);
  EXPECT_TRUE(tasc::is_rigid(M));
  EXPECT_NO_THROW(tasc::pose_from_matrix(M, "scene.json", "/camera/world_from_cam"));
  Eigen::Matrix4d scaled = M;
  scaled.topLeftCorner<3, 3>() *= 1.1;
  try {
    tasc::pose_from_matrix(scaled, "scene.json", "/camera/world_from_cam");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "/camera/world_from_cam");
    EXPECT_NE(e.problem().find("non-rigid"), std::string::npos);
  }
  Eigen::Matrix4d bad_row = M;
  bad_row(3, 0) = 0.5;
  EXPECT_THROW(tasc::pose_from_matrix(bad_row, "s", "f"), tasc::InputError);
  Eigen::Matrix4d nan = M;
  nan(1, 3) = std::nan("");
  EXPECT_THROW(tasc::pose_from_matrix(nan, "s", "f"), tasc::InputError);
}

TEST(Pose, ErrorTwistReachesTarget) {
  // Applying the error twist (position add, world-frame rotation exp) to current gives target.
  const tasc::Pose cur =
      tasc::make_pose(tasc::so3_exp(Vector3d(0.2, -0.4, 1.0)), Vector3d(0.1, 0.2, 0.3));
  const tasc::Pose tgt =
      tasc::make_pose(tasc::so3_exp(Vector3d(-1.0, 0.5, 0.2)), Vector3d(-0.3, 0.0, 0.9));
  const tasc::Vector6d e = tasc::pose_error(tgt, cur);
  EXPECT_LT((cur.translation() + e.head<3>() - tgt.translation()).norm(), 1e-15);
  EXPECT_LT((tasc::so3_exp(e.tail<3>()) * cur.linear() - tgt.linear()).norm(), 1e-12);
}
