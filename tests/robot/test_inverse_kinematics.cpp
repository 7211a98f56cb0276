// Full-pose IK: poses produced by forward kinematics of random in-limit configurations are found
// again (from seeds other than the true q), within the limits; far poses are unreachable.
#include <gtest/gtest.h>

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/inverse_kinematics.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

using tasc::Vector7d;

namespace {
Vector7d random_in_limits(tasc::Rng& rng, const tasc::JointLimits& l) {
  Vector7d q;
  for (int i = 0; i < 7; ++i) q(i) = rng.uniform(l.q_min_rad(i), l.q_max_rad(i));
  return q;
}
}  // namespace

TEST(InverseKinematics, RecoversRandomReachablePoses) {
  int total = 0, solved = 0;
  for (tasc::LimitSet set : {tasc::LimitSet::kHardware, tasc::LimitSet::kConservative}) {
    const tasc::Fr3Model model = tasc::make_fr3_model(set);
    tasc::Fr3Data data;
    tasc::Rng rng(set == tasc::LimitSet::kHardware ? 101 : 202);
    for (int k = 0; k < 100; ++k) {
      const Vector7d q_true = random_in_limits(rng, model.limits);
      const tasc::Pose target = tasc::forward_kinematics(model, q_true, data);
      // Seed: the home posture, or another random configuration; never q_true.
      const Vector7d seed = (k % 2 == 0) ? model.q_home_rad : random_in_limits(rng, model.limits);
      ASSERT_GT((seed - q_true).norm(), 1e-3);
      tasc::InverseKinematicsOptions opt;
      opt.random_seed = static_cast<std::uint64_t>(k);
      const tasc::InverseKinematicsResult r =
          tasc::solve_inverse_kinematics(model, target, seed, opt);
      ++total;
      // Judge with our own FK, not the solver's reported errors.
      ASSERT_TRUE(tasc::within_limits(model, r.q_rad)) << k;
      const tasc::Pose& T = tasc::forward_kinematics(model, r.q_rad, data);
      const double pos = (T.translation() - target.translation()).norm();
      const double rot = tasc::geodesic_angle(T.linear(), target.linear());
      EXPECT_NEAR(pos, r.position_error_m, 1e-12);
      EXPECT_NEAR(rot, r.rotation_error_rad, 1e-9);
      if (pos < 1e-5 && rot < 1e-4) ++solved;
      if (r.reachable) {
        EXPECT_LE(r.position_error_m, opt.position_tolerance_m);
        EXPECT_LE(r.rotation_error_rad, opt.rotation_tolerance_rad);
      }
      EXPECT_GE(r.seeds_tried, 1);
      EXPECT_LE(r.seeds_tried, opt.max_seeds);
    }
  }
  EXPECT_GE(solved, (99 * total + 99) / 100) << solved << " of " << total;
}

TEST(InverseKinematics, FarPoseIsUnreachableNotAnError) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  tasc::Fr3Data data;
  tasc::Pose target = tasc::forward_kinematics(model, model.q_home_rad, data);
  target.translation() += Eigen::Vector3d(2.0, 0.0, 0.0);  // 2 m away: beyond the ~0.9 m reach
  tasc::InverseKinematicsOptions opt;
  opt.max_seeds = 6;
  const tasc::InverseKinematicsResult r =
      tasc::solve_inverse_kinematics(model, target, model.q_home_rad, opt);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.seeds_tried, 6);
  EXPECT_GT(r.position_error_m, 1.0);
  EXPECT_TRUE(tasc::within_limits(model, r.q_rad));
  EXPECT_FALSE(r.termination.empty());
}

TEST(InverseKinematics, SeedOutsideLimitsIsClampedAndHomePoseIsImmediate) {
  const tasc::Fr3Model model = tasc::make_fr3_model(tasc::LimitSet::kConservative);
  tasc::Fr3Data data;
  const tasc::Pose target = tasc::forward_kinematics(model, model.q_home_rad, data);
  const tasc::InverseKinematicsResult r =
      tasc::solve_inverse_kinematics(model, target, model.q_home_rad, {});
  EXPECT_TRUE(r.reachable);
  EXPECT_EQ(r.seeds_tried, 1);
  Vector7d wild = Vector7d::Constant(10.0);
  const tasc::InverseKinematicsResult w = tasc::solve_inverse_kinematics(model, target, wild, {});
  EXPECT_TRUE(tasc::within_limits(model, w.q_rad));
  EXPECT_TRUE(w.reachable);
}

TEST(InverseKinematics, BadTargetThrowsInputError) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  tasc::Pose bad = tasc::Pose::Identity();
  bad.linear()(0, 0) = 2.0;
  EXPECT_THROW(tasc::solve_inverse_kinematics(model, bad, model.q_home_rad), tasc::InputError);
  tasc::Pose nan = tasc::Pose::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_THROW(tasc::solve_inverse_kinematics(model, nan, model.q_home_rad), tasc::InputError);
}
