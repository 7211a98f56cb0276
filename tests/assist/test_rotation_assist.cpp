#include <gtest/gtest.h>

#include <cmath>

#include "tasc/assist/rotation_assist.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"

using Eigen::Matrix3d;
using Eigen::Vector3d;

TEST(RotationAssist, GainScheduleIsTheAuthors) {
  const tasc::RotationAssistOptions o;
  EXPECT_DOUBLE_EQ(o.gain(0.0), 5.0);  // 20 / (1 + 3)
  EXPECT_NEAR(o.gain(1.0), 20.0 / (1.0 + 3.0 * std::exp(-2.5)), 1e-15);
  EXPECT_NEAR(o.gain(100.0), 20.0, 1e-12);
}

TEST(RotationAssist, StepsAlongTheGeodesicLikeSlerp) {
  // A small step w dt from R applied in the world frame lands on the slerp path from R to the
  // target, |w| dt of the way.
  tasc::Rng r(21);
  tasc::RotationAssistOptions o;
  o.max_speed_radps = 1e9;
  for (int trial = 0; trial < 200; ++trial) {
    const Matrix3d R =
        tasc::so3_exp(r.uniform(0, 3) * Vector3d(r.normal(), r.normal(), r.normal()).normalized());
    const Matrix3d T =
        tasc::so3_exp(r.uniform(0, 3) * Vector3d(r.normal(), r.normal(), r.normal()).normalized());
    const double angle = tasc::geodesic_angle(R, T);
    if (angle < 0.1 || angle > 3.0) continue;
    const Vector3d w = tasc::rotation_assist(R, T, true, 1.0, o);
    const double dt = 1e-3;
    const Matrix3d next = tasc::so3_exp(w * dt) * R;
    const double t = w.norm() * dt / angle;
    EXPECT_LT(tasc::geodesic_angle(next, tasc::slerp(R, T, t)), 1e-9);
    EXPECT_NEAR(w.norm(), o.gain(angle) * angle, 1e-9);
  }
}

TEST(RotationAssist, DeadBandSpeedLimitConfidenceAndInputGate) {
  const Matrix3d R = Matrix3d::Identity();
  const tasc::RotationAssistOptions o;
  EXPECT_EQ(tasc::rotation_assist(R, tasc::so3_exp(Vector3d(0.04, 0, 0)), true, 1, o),
            Vector3d::Zero());
  const Vector3d w = tasc::rotation_assist(R, tasc::so3_exp(Vector3d(0, 0, 1.5)), true, 1, o);
  EXPECT_NEAR(w.norm(), 2.5, 1e-12);  // K(1.5) * 1.5 > 2.5: clipped
  EXPECT_NEAR(w.normalized().z(), 1.0, 1e-12);
  EXPECT_EQ(tasc::rotation_assist(R, tasc::so3_exp(Vector3d(0, 0, 1.5)), false, 1, o),
            Vector3d::Zero());
  tasc::RotationAssistOptions c = o;
  c.scale_by_confidence = true;
  EXPECT_NEAR(tasc::rotation_assist(R, tasc::so3_exp(Vector3d(0, 0.2, 0)), true, 0.5, c).norm(),
              0.5 * o.gain(0.2) * 0.2, 1e-12);
}

TEST(RotationAssist, ClosedLoopConvergesIntoTheDeadBandWithoutTouchingTranslation) {
  Matrix3d R = Matrix3d::Identity();
  const Matrix3d T = tasc::so3_exp(Vector3d(0.3, -1.1, 2.0));
  const Vector3d u_t(0.05, -0.02, 0.01);
  double previous = tasc::geodesic_angle(R, T);
  for (int k = 0; k < 2000; ++k) {  // 1 kHz for 2 s
    const auto cmd =
        tasc::blend_command(u_t, Vector3d::Zero(), tasc::rotation_assist(R, T, true, 1.0));
    EXPECT_EQ(cmd.head<3>(), u_t);
    R = tasc::so3_exp(cmd.tail<3>() * 1e-3) * R;
    const double a = tasc::geodesic_angle(R, T);
    EXPECT_LE(a, previous + 1e-12);
    previous = a;
  }
  EXPECT_LT(previous, 0.05 + 1e-9);
  EXPECT_GT(previous, 0.04);  // stops at the dead band's edge, not beyond
}
