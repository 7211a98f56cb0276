#include <gtest/gtest.h>

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/inference/belief.hpp"

using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {
VectorXd action(double x, double y, double z) {
  VectorXd u = VectorXd::Zero(6);
  u << x, y, z, 0, 0, 0;
  return u;
}

// The authors' value and action cost written out with their literal constants (tasc.md), as an
// independent hand computation: k = 15, c = 0.1, L = 1.6, S = 0.075, tau = 0.05, factor 0.6.
double V_ref(double d) { return d <= 0.10 ? 7.5 * d * d + 0.1 * d : 0.6 * (1.6 * d - 0.075); }
double C_ref(double d) { return d > 0.10 ? 0.05 * 1.6 : 0.05 * (15.0 * d + 0.1); }
}  // namespace

TEST(GoalValue, OursIsContinuousAndC1AtDelta) {
  const tasc::GoalValueModel v;  // linear_scale 1
  const double d = v.delta_m, h = 1e-7;
  EXPECT_NEAR(v.value(d - h), v.value(d + h), 1e-6);
  const double left_slope = (v.value(d) - v.value(d - h)) / h;
  const double right_slope = (v.value(d + h) - v.value(d)) / h;
  EXPECT_NEAR(left_slope, right_slope, 1e-5);
  // action cost = tau V'(d) on both branches (finite differences)
  for (double x : {0.03, 0.07, 0.2, 0.9}) {
    const double dv = (v.value(x + 1e-7) - v.value(x - 1e-7)) / 2e-7;
    EXPECT_NEAR(v.action_cost(x), v.tau_s * dv, 1e-8);
  }
}

TEST(GoalValue, ReferenceJumpsAtDeltaAsTheAuthorsCodeDoes) {
  const tasc::GoalValueModel v = tasc::BeliefOptions::reference().value;
  for (double d : {0.0, 0.05, 0.1, 0.1000001, 0.3, 1.2}) {
    EXPECT_DOUBLE_EQ(v.value(d), V_ref(d)) << d;
    EXPECT_DOUBLE_EQ(v.action_cost(d), C_ref(d)) << d;
  }
  EXPECT_GT(v.value(0.1) - v.value(0.1 + 1e-9), 0.03);  // 0.085 vs 0.051
}

TEST(Belief, ReferenceMatchesHandComputation) {
  // Two goals; three ticks, one without input; the second tick crosses delta for goal 0; the
  // cap engages at the end. Every step below is the authors' update written out by hand.
  const Vector3d g0(0.12, 0.0, 0.0), g1(0.0, 0.3, 0.0);
  std::vector<Vector3d> eef = {Vector3d(0, 0, 0), Vector3d(0.02, 0, 0), Vector3d(0.02, 0, 0),
                               Vector3d(0.06, 0.0, 0.0)};
  std::vector<VectorXd> u = {action(0.4, 0, 0), action(0, 0, 0), action(0.8, 0.0, 0),
                             action(0.8, 0.0, 0)};
  // Then the user pushes toward goal 1 while the arm stands still, until the cap engages.
  for (int t = 0; t < 30; ++t) {
    eef.push_back(Vector3d(0.06, 0.0, 0.0));
    u.push_back(action(-1.2, 6.0, 0.0));
  }
  bool cap_engaged = false;
  tasc::BeliefFilter f(tasc::BeliefOptions::reference());
  f.reset({g0, g1}, eef[0]);

  // prior: p ~ exp(-d)
  double l0 = -0.12, l1 = -0.3;
  double lse = std::log(std::exp(l0) + std::exp(l1));
  l0 -= lse;
  l1 -= lse;
  EXPECT_NEAR(f.log_belief()(0), l0, 1e-12);
  EXPECT_NEAR(f.log_belief()(1), l1, 1e-12);

  auto hand_update = [&](const Vector3d& p, const VectorXd& a) {
    const Vector3d next = p + 0.05 * a.head<3>();
    const double d0 = (p - g0).norm(), d1 = (p - g1).norm();
    const double q0 = C_ref(d0) + V_ref((next - g0).norm());
    const double q1 = C_ref(d1) + V_ref((next - g1).norm());
    l0 = 0.95 * l0 + (V_ref(d0) - q0);
    l1 = 0.95 * l1 + (V_ref(d1) - q1);
    const double m = std::max(l0, l1);
    const double s = m + std::log(std::exp(l0 - m) + std::exp(l1 - m));
    l0 -= s;
    l1 -= s;
    const double p0 = std::exp(l0), p1 = std::exp(l1);
    if (std::max(p0, p1) > 0.99) {
      cap_engaged = true;
      const double diff_per = (std::max(p0, p1) - 0.99) / 1.0;
      l0 = std::log(p0 + diff_per);
      l1 = std::log(p1 + diff_per);
      if (p0 >= p1)
        l0 = std::log(0.99);
      else
        l1 = std::log(0.99);
    }
  };
  for (std::size_t t = 0; t < eef.size(); ++t) {
    const bool had_input = f.update(eef[t], u[t]);
    EXPECT_EQ(had_input, u[t].cwiseAbs().maxCoeff() > 1e-4);
    if (had_input) hand_update(eef[t], u[t]);
    EXPECT_NEAR(f.log_belief()(0), l0, 1e-12) << "tick " << t;
    EXPECT_NEAR(f.log_belief()(1), l1, 1e-12) << "tick " << t;
  }
  EXPECT_TRUE(cap_engaged);  // the trace exercises every branch of the update
}

TEST(Belief, CapKeepsADistributionAndPinsTheMaximum) {
  tasc::BeliefFilter f(tasc::BeliefOptions::reference());
  // Moving fast toward goal 0 with both others behind: the steady-state log-odds (increment /
  // (1 - decay) = 0.384 * 20) exceed log(0.99 / 0.005), so the cap must engage.
  const std::vector<Vector3d> goals = {Vector3d(1, 0, 0), Vector3d(-1, 0, 0), Vector3d(-1, 0.3, 0)};
  f.reset(goals, Vector3d::Zero());
  for (int t = 0; t < 200; ++t) f.update(Vector3d(0.001 * t, 0, 0), action(4.0, 0, 0));
  const VectorXd p = f.probabilities();
  EXPECT_NEAR(p.sum(), 1.0, 1e-12);
  EXPECT_NEAR(p.maxCoeff(), 0.99, 1e-12);
  EXPECT_EQ(f.argmax(), 0);
}

TEST(Belief, StraightMotionToOneGoalConverges) {
  // Five goals on a circle; the EEF moves straight toward each in turn at 0.1 m/s (20 Hz), under a
  // unit-magnitude command (the authors record normalised commands, unscaled).
  for (int target = 0; target < 5; ++target) {
    std::vector<Vector3d> goals;
    for (int g = 0; g < 5; ++g) {
      const double a = 2.0 * M_PI * g / 5.0;
      goals.emplace_back(0.5 + 0.3 * std::cos(a), 0.3 * std::sin(a), 0.0);
    }
    for (const bool reference : {false, true}) {
      tasc::BeliefFilter f(reference ? tasc::BeliefOptions::reference()
                                     : tasc::BeliefOptions::ours());
      Vector3d p(0.5, 0.0, 0.25);
      f.reset(goals, p);
      const Vector3d dir = (goals[target] - p).normalized();
      std::vector<double> prob, dist;
      int last_wrong = -1;
      for (int t = 0; t < 60; ++t) {
        dist.push_back((goals[target] - p).norm());
        f.update(p, action(dir.x(), dir.y(), dir.z()));
        p += 0.05 * 0.1 * dir;
        prob.push_back(f.probabilities()(target));
        if (f.argmax() != target) last_wrong = t;
      }
      // Ours rises monotonically all the way. The reference predictor only while its predicted
      // next position (0.05 m ahead) stays on the linear branch: once it crosses delta, the
      // 0.6 jump of V makes approaching the goal look costly and the belief dips (their flaw).
      bool dipped = false;
      for (std::size_t t = 3; t < prob.size(); ++t) {
        const bool clean = !reference || dist[t] - 0.05 > 0.10;
        if (clean) {
          EXPECT_GE(prob[t], prob[t - 1] - 1e-12) << "target " << target << " tick " << t;
        }
        if (prob[t] < prob[t - 1] - 1e-9) dipped = true;
      }
      EXPECT_EQ(dipped, reference);
      EXPECT_LT(last_wrong, 20) << "target " << target;
      EXPECT_EQ(f.argmax(), target);
      EXPECT_GT(prob.back(), 0.35);  // well above the uniform 0.2 of five goals
    }
  }
}

TEST(Belief, NoInputNoUpdateAndEmptyGoalSet) {
  tasc::BeliefFilter f;
  f.reset({}, Vector3d::Zero());
  EXPECT_FALSE(f.update(Vector3d::Zero(), action(1, 0, 0)));
  EXPECT_EQ(f.argmax(), -1);
  f.reset({Vector3d(1, 0, 0), Vector3d(0, 1, 0)}, Vector3d::Zero());
  const VectorXd before = f.log_belief();
  VectorXd tiny = action(5e-5, 0, 0);
  EXPECT_FALSE(f.update(Vector3d::Zero(), tiny));
  EXPECT_EQ(f.log_belief(), before);
  // rotation-only input counts as input (the authors test max |u| over all six entries)
  VectorXd rot = VectorXd::Zero(6);
  rot(4) = 0.3;
  EXPECT_TRUE(f.update(Vector3d::Zero(), rot));
}

TEST(Belief, LogSumExpStable) {
  VectorXd x(3);
  x << 1000.0, 1000.0, -1000.0;
  EXPECT_NEAR(tasc::log_sum_exp(x), 1000.0 + std::log(2.0), 1e-12);
}
