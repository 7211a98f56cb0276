// Differential IK: limits hold at every step (checked with an independent implementation of
// fr3.md's speed formula), deadlock is reported, and feasible twists are tracked (achieved twist
// checked by finite differences of forward kinematics).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/differential_ik.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/kinematics.hpp"

using Eigen::Vector3d;
using tasc::Vector6d;
using tasc::Vector7d;

namespace {

// fr3.md's limits typed in again (not read from the library), for an independent check.
struct RefLimits {
  double q_min[7], q_max[7], v_max[7], off[7], dec[7];
  bool pos_dep;
};
RefLimits reference_limits(tasc::LimitSet s) {
  if (s == tasc::LimitSet::kHardware) {
    return {{-2.9007, -1.8361, -2.9007, -3.0770, -2.8763, 0.4398, -3.0508},
            {2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508},
            {2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26},
            {0.6599, 0.2517, 0.2000, 0.3533, 0.5757, 0.4878, 0.4628},
            {6.0, 2.585, 3.5, 4.0, 17.0, 5.5, 17.0},
            true};
  }
  return {{-2.3476, -1.5454, -2.4937, -2.7714, -2.5100, 0.7773, -2.7045},
          {2.3476, 1.5454, 2.4937, -0.4226, 2.5100, 4.2841, 2.7045},
          {2, 1, 1.5, 1.25, 3, 1.5, 3},
          {0, 0, 0, 0, 0, 0, 0},
          {0, 0, 0, 0, 0, 0, 0},
          false};
}

// Returns an empty string when qdot at q (for period dt) respects every limit, else what failed.
std::string violation(const RefLimits& L, const Vector7d& q, const Vector7d& qdot, double dt) {
  for (int i = 0; i < 7; ++i) {
    double up = L.v_max[i], down = L.v_max[i];
    if (L.pos_dep) {
      up = std::min(
          up,
          std::max(0.0, -L.off[i] + std::sqrt(std::max(0.0, 2 * L.dec[i] * (L.q_max[i] - q(i))))));
      down = std::min(
          down,
          std::max(0.0, -L.off[i] + std::sqrt(std::max(0.0, 2 * L.dec[i] * (q(i) - L.q_min[i])))));
    }
    if (qdot(i) > up || qdot(i) < -down) {
      return "joint " + std::to_string(i + 1) + " speed " + std::to_string(qdot(i));
    }
    const double next = q(i) + qdot(i) * dt;
    if (next > L.q_max[i] || next < L.q_min[i]) {
      return "joint " + std::to_string(i + 1) + " position " + std::to_string(next);
    }
  }
  return "";
}

}  // namespace

TEST(DifferentialIk, RandomTwistsNeverViolateLimits) {
  for (tasc::LimitSet set : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative}) {
    const tasc::Fr3Model model = tasc::make_fr3_model(set);
    const RefLimits ref = reference_limits(set);
    tasc::Fr3Data data;
    tasc::DifferentialIkOptions opt;
    tasc::Rng rng(set == tasc::LimitSet::kHardware ? 7 : 8);
    Vector7d q = model.q_home_rad;
    Vector6d twist = Vector6d::Zero();
    int limited_steps = 0, at_bound_steps = 0;
    const int steps = 6000;
    for (int k = 0; k < steps; ++k) {
      if (k % 150 == 0) {  // a new random command, large enough to drive joints into their limits
        for (int j = 0; j < 3; ++j) twist(j) = rng.normal(0.0, 0.4);
        for (int j = 3; j < 6; ++j) twist(j) = rng.normal(0.0, 1.0);
      }
      const double dt = (k % 3 == 0) ? 0.01 : 0.001;
      const tasc::DifferentialIkStep s = tasc::differential_ik_step(model, q, twist, dt, opt, data);
      ASSERT_TRUE(s.qdot_rad_s.allFinite());
      const std::string v = violation(ref, q, s.qdot_rad_s, dt);
      ASSERT_EQ(v, "") << tasc::limit_set_name(set) << " step " << k;
      if (s.limited) ++limited_steps;
      q += s.qdot_rad_s * dt;
      for (int i = 0; i < 7; ++i)
        if (q(i) > ref.q_max[i] - 0.05 || q(i) < ref.q_min[i] + 0.05) {
          ++at_bound_steps;
          break;
        }
    }
    // The test only means something if the limits were actually exercised.
    EXPECT_GT(limited_steps, steps / 20) << tasc::limit_set_name(set);
    EXPECT_GT(at_bound_steps, steps / 20) << tasc::limit_set_name(set);
  }
}

TEST(DifferentialIk, DrivingAwayFromBaseEndsInReportedDeadlock) {
  for (tasc::LimitSet set : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative}) {
    const tasc::Fr3Model model = tasc::make_fr3_model(set);
    const RefLimits ref = reference_limits(set);
    tasc::Fr3Data data;
    const tasc::DifferentialIkOptions opt;
    tasc::DeadlockOptions dopt;
    dopt.duration_s = 0.5;
    tasc::DeadlockDetector detector(dopt);
    Vector7d q = model.q_home_rad;
    Vector6d twist = Vector6d::Zero();
    twist(0) = 0.2;  // the home TCP is at y = 0, x > 0: +x is straight away from the base
    const double dt = 0.001;
    double t_deadlock = -1.0, x_start = 0.0, x_end = 0.0;
    for (int k = 0; k < 8000; ++k) {
      const tasc::DifferentialIkStep s = tasc::differential_ik_step(model, q, twist, dt, opt, data);
      if (k == 0) x_start = data.base_from_tcp().translation().x();
      ASSERT_EQ(violation(ref, q, s.qdot_rad_s, dt), "")
          << tasc::limit_set_name(set) << " step " << k;
      if (k < 500) {
        EXPECT_GT(s.tracking_ratio, 0.99) << "feasible at first, step " << k;
      }
      q += s.qdot_rad_s * dt;
      if (detector.update(twist, s.twist_achieved, dt)) {
        t_deadlock = (k + 1) * dt;
        x_end = tasc::forward_kinematics(model, q, data).translation().x();
        break;
      }
    }
    ASSERT_GT(t_deadlock, 0.0) << tasc::limit_set_name(set) << ": stalled silently";
    EXPECT_GT(t_deadlock, 1.0);                                     // it did move out first...
    EXPECT_GT(x_end - x_start, 0.15) << tasc::limit_set_name(set);  // ...a good way
    EXPECT_GE(detector.stalled_for_s(), 0.5 - 1e-9);
  }
}

TEST(DifferentialIk, FeasibleSmallTwistIsTrackedAndAchievedTwistIsReal) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  tasc::Fr3Data data, probe;
  tasc::DifferentialIkOptions opt;
  tasc::Rng rng(5);
  int checked = 0;
  for (int k = 0; k < 30; ++k) {
    Vector7d q = model.q_home_rad;
    if (k > 0)
      for (int i = 0; i < 7; ++i) q(i) += rng.uniform(-0.4, 0.4);
    Vector6d twist;
    twist << 0.01, -0.02, 0.005, 0.02, 0.0, -0.01;
    const tasc::DifferentialIkStep s =
        tasc::differential_ik_step(model, q, twist, 0.001, opt, data);
    if (s.manipulability < opt.manipulability_threshold) continue;  // damped region: not exact
    ++checked;
    EXPECT_FALSE(s.limited);
    EXPECT_LT((s.twist_achieved - twist).norm(), 1e-9 * twist.norm()) << k;
    EXPECT_NEAR(s.tracking_ratio, 1.0, 1e-9);
    EXPECT_LT(s.tracking_error, 1e-9);
    // Achieved twist vs finite differences of FK along qdot.
    const double eps = 1e-6;
    const tasc::Pose Tp = tasc::forward_kinematics(model, q + eps * s.qdot_rad_s, probe);
    const tasc::Pose Tm = tasc::forward_kinematics(model, q - eps * s.qdot_rad_s, probe);
    const Vector3d v = (Tp.translation() - Tm.translation()) / (2 * eps);
    const Vector3d w = tasc::so3_log(Tp.linear() * Tm.linear().transpose()) / (2 * eps);
    EXPECT_LT((v - twist.head<3>()).norm(), 1e-8);
    EXPECT_LT((w - twist.tail<3>()).norm(), 1e-8);
  }
  EXPECT_GE(checked, 25);
}

TEST(DifferentialIk, PostureTermStaysInNullSpace) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kHardware);
  tasc::Fr3Data data;
  tasc::DifferentialIkOptions opt;
  opt.posture_gain_per_s = 1.0;
  Vector7d q = model.q_home_rad;
  q(2) += 0.3;  // elbow rotated away from the rest posture
  q(0) -= 0.2;
  const Vector6d zero = Vector6d::Zero();
  const tasc::DifferentialIkStep s = tasc::differential_ik_step(model, q, zero, 0.001, opt, data);
  EXPECT_GT(s.qdot_rad_s.norm(), 0.05);                  // it moves the joints...
  EXPECT_LT(s.twist_achieved.norm(), 1e-10);             // ...without moving the TCP
  EXPECT_LT(s.qdot_rad_s.dot(q - opt.q_rest_rad), 0.0);  // toward the rest posture
}

TEST(DeadlockDetector, NeedsSustainedStallAboveMinimumCommand) {
  tasc::DeadlockOptions o;
  o.duration_s = 0.5;
  o.tracking_ratio_threshold = 0.5;
  o.min_commanded_speed = 0.01;
  tasc::DeadlockDetector d(o);
  Vector6d cmd = Vector6d::Zero(), none = Vector6d::Zero(), half = Vector6d::Zero();
  cmd(0) = 0.1;
  half(0) = 0.06;  // ratio 0.6: followed well enough
  for (int k = 0; k < 499; ++k) EXPECT_FALSE(d.update(cmd, none, 0.001)) << k;
  EXPECT_FALSE(d.update(cmd, half, 0.001));  // interruption restarts the timer
  EXPECT_EQ(d.stalled_for_s(), 0.0);
  for (int k = 0; k < 499; ++k) EXPECT_FALSE(d.update(cmd, none, 0.001));
  EXPECT_TRUE(d.update(cmd, none, 0.001));
  EXPECT_TRUE(d.update(cmd, cmd, 0.001));  // latched
  d.reset();
  EXPECT_FALSE(d.deadlocked());
  // A command below the minimum speed is "not commanding": never a deadlock.
  Vector6d tiny = Vector6d::Zero();
  tiny(1) = 0.005;
  for (int k = 0; k < 2000; ++k) EXPECT_FALSE(d.update(tiny, none, 0.001));
  // Rotation counts through rotation_scale_m: 0.2 rad/s * 0.1 m = 0.02 m/s > 0.01.
  Vector6d spin = Vector6d::Zero();
  spin(5) = 0.2;
  for (int k = 0; k < 499; ++k) EXPECT_FALSE(d.update(spin, none, 0.001));
  EXPECT_TRUE(d.update(spin, none, 0.001));
}

TEST(DeadlockDetector, RejectsBadOptions) {
  tasc::DeadlockOptions o;
  o.duration_s = 0.0;
  EXPECT_THROW(tasc::DeadlockDetector{o}, tasc::InputError);
  tasc::DifferentialIkOptions d;
  d.min_direction_scale = 1.5;
  EXPECT_THROW(d.validate(), tasc::InputError);
}

TEST(DifferentialIk, SpeedLimitScalesWholeQdotKeepingDirection) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kConservative);
  const RefLimits ref = reference_limits(tasc::LimitSet::kConservative);
  tasc::Fr3Data data;
  tasc::DifferentialIkOptions opt;
  opt.posture_gain_per_s = 0.0;  // pure task: qdot is then exactly proportional to the command
  Vector6d twist;
  twist << 0.6, 0.3, -0.2, 0.0, 0.0, 0.0;  // too fast for the conservative speed limits at home
  const tasc::DifferentialIkStep s =
      tasc::differential_ik_step(model, model.q_home_rad, twist, 0.001, opt, data);
  EXPECT_EQ(violation(ref, model.q_home_rad, s.qdot_rad_s, 0.001), "");
  ASSERT_TRUE(s.limited);
  ASSERT_EQ(s.locked_joints, 0);
  EXPECT_GT(s.scale, opt.min_direction_scale);
  EXPECT_LT(s.scale, 1.0);
  // Direction kept: the achieved twist is the commanded one, shortened.
  EXPECT_LT((s.twist_achieved - s.scale * twist).norm(), 1e-9);
  EXPECT_NEAR(s.tracking_ratio, s.scale, 1e-9);
  // ...and one joint sits exactly at its speed limit (the scale is the largest feasible one).
  double tightest = 0.0;
  for (int i = 0; i < 7; ++i)
    tightest = std::max(tightest, std::abs(s.qdot_rad_s(i)) / ref.v_max[i]);
  EXPECT_NEAR(tightest, 1.0, 1e-12);
}
