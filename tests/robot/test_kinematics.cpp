// Forward kinematics, Jacobian, manipulability and limits of the FR3, each checked against an
// independent computation (fr3.md's check value, a second FK written with Eigen transforms,
// finite differences, singular values, hand arithmetic).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

using Eigen::Matrix3d;
using Eigen::Vector3d;
using tasc::Vector7d;

namespace {

Vector7d home() {
  Vector7d q;
  q << 0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4;
  return q;
}

Vector7d random_in_limits(tasc::Rng& rng, const tasc::JointLimits& l) {
  Vector7d q;
  for (int i = 0; i < 7; ++i) q(i) = rng.uniform(l.q_min_rad(i), l.q_max_rad(i));
  return q;
}

// Second FK, straight from fr3.md's table with Eigen's transform algebra.
Eigen::Isometry3d reference_tcp(const Vector7d& q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double alpha[8] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2, 0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 8; ++i) {
    const double qi = i < 7 ? q(i) : 0.0;
    T = T * Eigen::AngleAxisd(alpha[i], Vector3d::UnitX()) * Eigen::Translation3d(a[i], 0, 0) *
        Eigen::AngleAxisd(qi, Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]);
  }
  return T * Eigen::AngleAxisd(-M_PI / 4, Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, 0.1034);
}

}  // namespace

TEST(Fr3Kinematics, HomeTcpMatchesPublishedCheckValue) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  tasc::Fr3Data data;
  const tasc::Pose& T = tasc::forward_kinematics(model, home(), data);
  EXPECT_NEAR(T.translation().x(), 0.30689, 1e-5);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-5);
  EXPECT_NEAR(T.translation().z(), 0.48688, 1e-5);
  const Matrix3d expected = Eigen::Vector3d(1, -1, -1).asDiagonal();
  EXPECT_LT((T.linear() - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(model.q_home_rad.isApprox(home(), 1e-15));
}

TEST(Fr3Kinematics, AllFramesAgreeWithEigenTransformChain) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  tasc::Fr3Data data;
  tasc::Rng rng(11);
  for (int k = 0; k < 100; ++k) {
    const Vector7d q = random_in_limits(rng, model.limits);
    const tasc::Pose& T = tasc::forward_kinematics(model, q, data);
    const Eigen::Isometry3d R = reference_tcp(q);
    EXPECT_LT((T.matrix() - R.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    // Hand sits 0.1034 m above the TCP along the TCP z axis, flange at the same point as the hand.
    const tasc::Pose& hand = data.base_from(tasc::Fr3Frame::kHand);
    const tasc::Pose& flange = data.base_from(tasc::Fr3Frame::kFlange);
    EXPECT_LT((T.translation() - hand.translation() - 0.1034 * T.linear().col(2)).norm(), 1e-12);
    EXPECT_LT((hand.translation() - flange.translation()).norm(), 1e-12);
    // Joint 1 frame is a pure z rotation by q1 at height 0.333.
    const tasc::Pose& j1 = data.base_from(tasc::Fr3Frame::kJoint1);
    EXPECT_LT((j1.translation() - Vector3d(0, 0, 0.333)).norm(), 1e-15);
    EXPECT_NEAR(std::atan2(j1.linear()(1, 0), j1.linear()(0, 0)), q(0), 1e-12);
  }
}

TEST(Fr3Kinematics, JacobianMatchesCentralDifferences) {
  for (tasc::LimitSet set : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative}) {
    const tasc::Fr3Model model = tasc::make_fr3_model(set);
    tasc::Fr3Data data, probe;
    tasc::Rng rng(21);
    const double h = 1e-6;
    double worst = 0.0;
    for (int k = 0; k < 200; ++k) {
      const Vector7d q = random_in_limits(rng, model.limits);
      const tasc::Jacobian6x7 J = tasc::compute_tcp_jacobian(model, q, data);
      for (int i = 0; i < 7; ++i) {
        Vector7d qp = q, qm = q;
        qp(i) += h;
        qm(i) -= h;
        const tasc::Pose Tp = tasc::forward_kinematics(model, qp, probe);
        const tasc::Pose Tm = tasc::forward_kinematics(model, qm, probe);
        const Vector3d dv = (Tp.translation() - Tm.translation()) / (2 * h);
        const Vector3d dw = tasc::so3_log(Tp.linear() * Tm.linear().transpose()) / (2 * h);
        worst = std::max(worst, (dv - J.block<3, 1>(0, i)).cwiseAbs().maxCoeff());
        worst = std::max(worst, (dw - J.block<3, 1>(3, i)).cwiseAbs().maxCoeff());
      }
    }
    EXPECT_LT(worst, 1e-6) << tasc::limit_set_name(set);
  }
}

TEST(Fr3Kinematics, ManipulabilityIsProductOfSingularValues) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  tasc::Fr3Data data;
  tasc::Rng rng(31);
  for (int k = 0; k < 100; ++k) {
    const Vector7d q = random_in_limits(rng, model.limits);
    const tasc::Jacobian6x7 J = tasc::compute_tcp_jacobian(model, q, data);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
    const double product = svd.singularValues().prod();
    EXPECT_NEAR(tasc::manipulability(J), product, 1e-9 + 1e-7 * product);
  }
  EXPECT_GT(tasc::manipulability(model, home(), data), 0.02);
}

TEST(Fr3Kinematics, ManipulabilityVanishesAtKnownSingularity) {
  // q = 0: arm upright, the offsets a4 and a5 cancel, so the axes of joints 1, 3 and 5 coincide
  // (three identical Jacobian columns, rank <= 5). Outside the limits, but kinematics is defined.
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  tasc::Fr3Data data;
  const tasc::Jacobian6x7 J = tasc::compute_tcp_jacobian(model, Vector7d::Zero(), data);
  EXPECT_LT((J.col(0) - J.col(2)).norm(), 1e-12);
  EXPECT_LT((J.col(0) - J.col(4)).norm(), 1e-12);
  EXPECT_LT(tasc::manipulability(J), 1e-9);
  // Near it (q2 = 1e-3, q4 = -1e-3) it is small but not zero: a distance-to-singularity measure.
  Vector7d q = Vector7d::Zero();
  q(1) = 1e-3;
  q(3) = -1e-3;
  const double w = tasc::manipulability(model, q, data);
  EXPECT_GT(w, 0.0);
  EXPECT_LT(w, 1e-3);
}

TEST(Fr3Limits, NamesRoundTripAndBadNameIsUsageError) {
  for (tasc::LimitSet s : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative})
    EXPECT_EQ(tasc::parse_limit_set(tasc::limit_set_name(s)), s);
  EXPECT_STREQ(tasc::limit_set_name(tasc::LimitSet::kHardware), "hardware");
  EXPECT_STREQ(tasc::limit_set_name(tasc::LimitSet::kConservative), "conservative");
  EXPECT_THROW(tasc::parse_limit_set("Hardware"), tasc::UsageError);
  EXPECT_THROW(tasc::parse_limit_set(""), tasc::UsageError);
}

TEST(Fr3Limits, WithinLimitsChecksEveryJointAndBothSets) {
  const tasc::JointLimits hw = tasc::fr3_joint_limits(tasc::LimitSet::kHardware);
  const tasc::JointLimits cons = tasc::fr3_joint_limits(tasc::LimitSet::kConservative);
  EXPECT_TRUE(tasc::within_limits(hw, home()));
  EXPECT_TRUE(tasc::within_limits(cons, home()));
  // q4 = -0.2 is fine for the hardware (-0.1169) but not the conservative (-0.4226) set.
  Vector7d q = home();
  q(3) = -0.2;
  EXPECT_TRUE(tasc::within_limits(hw, q));
  EXPECT_FALSE(tasc::within_limits(cons, q));
  for (int i = 0; i < 7; ++i) {
    Vector7d above = home(), below = home();
    above(i) = hw.q_max_rad(i) + 1e-9;
    below(i) = hw.q_min_rad(i) - 1e-9;
    EXPECT_FALSE(tasc::within_limits(hw, above)) << i;
    EXPECT_FALSE(tasc::within_limits(hw, below)) << i;
    EXPECT_TRUE(tasc::within_limits(hw, above, 1e-8)) << i;
  }
  q = home();
  q(2) = std::nan("");
  EXPECT_FALSE(tasc::within_limits(hw, q));
}

TEST(Fr3Limits, SpeedLimitMatchesHandComputation) {
  const tasc::JointLimits hw = tasc::fr3_joint_limits(tasc::LimitSet::kHardware);
  Vector7d q = home();
  // Joint 1 at 2.8 rad: up = -0.6599 + sqrt(2*6*(2.9007-2.8)) = -0.6599 + sqrt(1.2084)
  //   = -0.6599 + 1.099272... = 0.439372...; down = min(2.62, -0.6599 + sqrt(12*5.7007)) = 2.62.
  q(0) = 2.8;
  // Joint 4 at -0.2: up = -0.3533 + sqrt(8*0.0831) = -0.3533 + 0.815353... = 0.462053...;
  //   down = -0.3533 + sqrt(8*2.877) = -0.3533 + 4.797499... -> capped at 2.62.
  q(3) = -0.2;
  // Joint 6 at 0.45, 0.0102 above q_min: sqrt(11*0.0102) = 0.334963... < offset 0.4878 -> 0.
  q(5) = 0.45;
  // Joint 2 at 0 (far from both limits): sqrt(5.17*1.8361) = 3.0810... - 0.2517 -> capped 2.62.
  q(1) = 0.0;
  // Joint 5 at -2.8: toward q_min sqrt(34*0.0763) = 1.610652... - 0.5757 = 1.034952...
  q(4) = -2.8;
  const tasc::SpeedBounds b = tasc::speed_bounds(hw, q);
  EXPECT_NEAR(b.upper_rad_s(0), 0.4393725, 1e-6);
  EXPECT_NEAR(b.lower_rad_s(0), -2.62, 1e-12);
  EXPECT_NEAR(b.upper_rad_s(3), 0.4620527, 1e-6);
  EXPECT_NEAR(b.lower_rad_s(3), -2.62, 1e-12);
  EXPECT_EQ(b.lower_rad_s(5), 0.0);
  EXPECT_GT(b.upper_rad_s(5), 0.0);
  EXPECT_NEAR(b.upper_rad_s(1), 2.62, 1e-12);
  EXPECT_NEAR(b.lower_rad_s(1), -2.62, 1e-12);
  EXPECT_NEAR(b.lower_rad_s(4), -1.0349520, 1e-6);
  EXPECT_NEAR(b.upper_rad_s(4), 5.26, 1e-12);
  // At and beyond a limit: no speed toward it.
  q = home();
  q(6) = hw.q_max_rad(6) + 0.1;
  EXPECT_EQ(tasc::speed_bounds(hw, q).upper_rad_s(6), 0.0);

  // Conservative set: rectangular, whatever q.
  const tasc::JointLimits cons = tasc::fr3_joint_limits(tasc::LimitSet::kConservative);
  q = home();
  q(0) = 2.3;
  const tasc::SpeedBounds c = tasc::speed_bounds(cons, q);
  const double expected[7] = {2, 1, 1.5, 1.25, 3, 1.5, 3};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(c.upper_rad_s(i), expected[i]);
    EXPECT_EQ(c.lower_rad_s(i), -expected[i]);
  }
}
