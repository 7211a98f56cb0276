// Jaw flips, farthest point sampling, reachability and the least-rotation choice, each checked
// against an independent computation (AngleAxis rotations, brute-force minima over so3_log
// angles, the 2-approximation bound of greedy dispersion, forward kinematics).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/robot/kinematics.hpp"

namespace tasc {
namespace {

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

std::vector<GraspCandidate> random_candidates(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<GraspCandidate> c(n);
  for (auto& g : c) {
    g.world_from_grasp = make_pose(
        random_rotation(rng),
        Eigen::Vector3d(rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0, 0.2)));
    g.width_m = rng.uniform(0.01, 0.07);
  }
  return c;
}

// Angle from the rotation vector (a different formula from the choice's quaternion one).
double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return so3_log(a.transpose() * b).norm();
}

TEST(JawFlip, IsPiAboutTheApproachAxisSameTcp) {
  const auto cands = random_candidates(20, 1);
  for (const auto& c : cands) {
    const GraspCandidate f = jaw_flipped(c);
    const Eigen::Matrix3d expected =
        c.world_from_grasp.linear() *
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_LT((f.world_from_grasp.linear() - expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(f.world_from_grasp.translation(), c.world_from_grasp.translation());
    EXPECT_EQ(f.world_from_grasp.linear().col(2), c.world_from_grasp.linear().col(2));
    EXPECT_NEAR(angle_between(f.world_from_grasp.linear(), c.world_from_grasp.linear()), M_PI,
                1e-9);
    EXPECT_TRUE(f.flipped);
    EXPECT_EQ(f.width_m, c.width_m);
  }
  const auto both = with_jaw_flips(cands);
  ASSERT_EQ(both.size(), 2 * cands.size());
  for (std::size_t i = 0; i < cands.size(); ++i) {
    EXPECT_FALSE(both[2 * i].flipped);
    EXPECT_TRUE(both[2 * i + 1].flipped);
    EXPECT_EQ(both[2 * i].world_from_grasp.matrix(), cands[i].world_from_grasp.matrix());
    EXPECT_EQ(both[2 * i + 1].world_from_grasp.translation(),
              cands[i].world_from_grasp.translation());
  }
  // Already-flipped entries are not doubled.
  EXPECT_EQ(with_jaw_flips(both).size(), 3 * cands.size());
}

TEST(ChooseLeastRotation, IsTheBruteForceMinimumOverCandidatesAndFlips) {
  Rng rng(42);
  for (int trial = 0; trial < 300; ++trial) {
    const auto cands =
        with_jaw_flips(random_candidates(5, 100 + static_cast<std::uint64_t>(trial)));
    const Eigen::Matrix3d R_tcp = random_rotation(rng);
    const GraspChoice choice = choose_least_rotation(cands, R_tcp);
    double best = 1e9;
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < cands.size(); ++i) {
      const double a = angle_between(R_tcp, cands[i].world_from_grasp.linear());
      if (a < best) {
        best = a;
        best_i = i;
      }
    }
    ASSERT_LT(choice.index, cands.size());
    EXPECT_NEAR(choice.rotation_rad, best, 1e-9);
    // Same index unless two candidates are within 1e-9 rad of each other.
    if (choice.index != best_i) {
      EXPECT_NEAR(angle_between(R_tcp, cands[choice.index].world_from_grasp.linear()), best, 1e-9);
    }
    // Including the flips never makes it worse than without them.
    std::vector<GraspCandidate> originals;
    for (std::size_t i = 0; i < cands.size(); i += 2) originals.push_back(cands[i]);
    EXPECT_LE(choice.rotation_rad, choose_least_rotation(originals, R_tcp).rotation_rad + 1e-12);
  }
}

TEST(ChooseLeastRotation, SmallAnglesAreAccurateAndEmptyGivesNone) {
  GraspCandidate g;
  const double small = 1e-7;
  g.world_from_grasp =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(small, Eigen::Vector3d(1, 2, 3).normalized())),
                Eigen::Vector3d::Zero());
  const GraspChoice c = choose_least_rotation({g}, Eigen::Matrix3d::Identity());
  EXPECT_EQ(c.index, 0u);
  EXPECT_NEAR(c.rotation_rad, small, 1e-15);
  const GraspChoice none = choose_least_rotation({}, Eigen::Matrix3d::Identity());
  EXPECT_EQ(none.index, GraspChoice::kNone);
}

TEST(ChooseReference, NearestCandidateThenTheSmallerOfItAndItsFlip) {
  Rng rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const auto cands = random_candidates(6, 500 + static_cast<std::uint64_t>(trial));
    const Pose tcp = make_pose(random_rotation(rng),
                               Eigen::Vector3d(rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), 0.3));
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < cands.size(); ++i) {
      if ((cands[i].world_from_grasp.translation() - tcp.translation()).norm() <
          (cands[nearest].world_from_grasp.translation() - tcp.translation()).norm())
        nearest = i;
    }
    const double a0 = angle_between(tcp.linear(), cands[nearest].world_from_grasp.linear());
    const double a1 = angle_between(
        tcp.linear(), cands[nearest].world_from_grasp.linear() *
                          Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix());
    const GraspChoice c = choose_reference(cands, tcp);
    EXPECT_EQ(c.index, 2 * nearest + (a1 < a0 ? 1 : 0));
    EXPECT_NEAR(c.rotation_rad, std::min(a0, a1), 1e-9);
  }
}

double min_pairwise(const std::vector<GraspCandidate>& s, double w) {
  double m = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) m = std::min(m, grasp_distance(s[i], s[j], w));
  return m;
}

TEST(FarthestPointSubset, GreedyPicksAndDispersionAgainstRandomSubsets) {
  for (const double w : {0.0, 0.05}) {
    const auto cands = random_candidates(40, 9);
    const std::size_t K = kDefaultGraspSubsetSize;
    const auto subset = farthest_point_subset(cands, K, 3, w);
    ASSERT_EQ(subset.size(), K);
    // Independent distance (not grasp_distance) for the greedy property: each pick after the first
    // maximises the distance to the nearest earlier pick.
    auto dist = [&](const GraspCandidate& a, const GraspCandidate& b) {
      return (a.world_from_grasp.translation() - b.world_from_grasp.translation()).norm() +
             w * angle_between(a.world_from_grasp.linear(), b.world_from_grasp.linear());
    };
    for (std::size_t k = 1; k < K; ++k) {
      auto nearest_picked = [&](const GraspCandidate& c) {
        double m = 1e300;
        for (std::size_t j = 0; j < k; ++j) m = std::min(m, dist(c, subset[j]));
        return m;
      };
      double best = 0;
      for (const auto& c : cands) best = std::max(best, nearest_picked(c));
      EXPECT_NEAR(nearest_picked(subset[k]), best, 1e-12);
    }
    // Greedy farthest point sampling is a 2-approximation of the best min-distance subset, so no
    // random subset can beat it by more than a factor 2; it also beats the median random one.
    const double fps = min_pairwise(subset, w);
    Rng rng(77);
    std::vector<double> random_mins;
    for (int r = 0; r < 2000; ++r) {
      std::vector<std::size_t> idx(cands.size());
      std::iota(idx.begin(), idx.end(), 0);
      for (std::size_t i = 0; i < K; ++i)
        std::swap(idx[i], idx[i + static_cast<std::size_t>(rng.uniform_int(
                                      0, static_cast<std::int64_t>(idx.size() - i - 1)))]);
      std::vector<GraspCandidate> s;
      for (std::size_t i = 0; i < K; ++i) s.push_back(cands[idx[i]]);
      random_mins.push_back(min_pairwise(s, w));
    }
    std::sort(random_mins.begin(), random_mins.end());
    EXPECT_GE(fps, 0.5 * random_mins.back());
    EXPECT_GE(fps, random_mins[random_mins.size() / 2]);
    EXPECT_GE(fps, random_mins[random_mins.size() * 9 / 10]);
  }
}

TEST(FarthestPointSubset, DeterministicAndEdgeCases) {
  const auto cands = random_candidates(30, 2);
  const auto a = farthest_point_subset(cands, 5, 1), b = farthest_point_subset(cands, 5, 1);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(a[i].world_from_grasp.matrix(), b[i].world_from_grasp.matrix());
  // Different seeds start from different candidates (for at least one of several seeds).
  bool differs = false;
  for (std::uint64_t s = 2; s < 10 && !differs; ++s)
    differs = farthest_point_subset(cands, 5, s)[0].world_from_grasp.matrix() !=
              a[0].world_from_grasp.matrix();
  EXPECT_TRUE(differs);
  EXPECT_EQ(farthest_point_subset(cands, 100, 1).size(), cands.size());
  EXPECT_TRUE(farthest_point_subset(cands, 0, 1).empty());
  EXPECT_TRUE(farthest_point_subset({}, 5, 1).empty());
}

TEST(Pregrasp, IsSevenCentimetresBackAlongTheApproach) {
  const auto c = random_candidates(5, 3);
  for (const auto& g : c) {
    const Pose pre = pregrasp_pose(g);
    EXPECT_LT((pre.translation() -
               (g.world_from_grasp.translation() - 0.07 * g.world_from_grasp.linear().col(2)))
                  .norm(),
              1e-15);
    EXPECT_EQ(pre.linear(), g.world_from_grasp.linear());
  }
}

TEST(ReachableGrasps, KeepsPosesFromForwardKinematicsDropsFarOnes) {
  const Fr3Model model = make_fr3_model();
  Fr3Data data;
  // A grasp straight below the home TCP, 0.15 m lower (reachable, and so is the pre-grasp).
  const Pose home = forward_kinematics(model, model.q_home_rad, data);
  GraspCandidate near_grasp;
  near_grasp.world_from_grasp = home;
  near_grasp.world_from_grasp.translation().z() -= 0.15;
  GraspCandidate far_grasp = near_grasp;
  far_grasp.world_from_grasp.translation() =
      Eigen::Vector3d(1.5, 0.0, 0.2);  // beyond the 0.855 m reach
  ReachabilityOptions options;
  std::vector<ReachableGrasp> details;
  const auto kept =
      reachable_grasps({far_grasp, near_grasp}, model, model.q_home_rad, options, &details);
  ASSERT_EQ(kept.size(), 1u);
  ASSERT_EQ(details.size(), 1u);
  EXPECT_EQ(details[0].input_index, 1u);
  // The returned joints reach the grasp and the pre-grasp (checked by forward kinematics) inside
  // the limits.
  const Pose at_grasp = forward_kinematics(model, details[0].q_grasp_rad, data);
  EXPECT_LT((at_grasp.translation() - near_grasp.world_from_grasp.translation()).norm(), 1e-5);
  EXPECT_LT(angle_between(at_grasp.linear(), near_grasp.world_from_grasp.linear()), 1e-4);
  const Pose at_pre = forward_kinematics(model, details[0].q_pregrasp_rad, data);
  EXPECT_LT((at_pre.translation() - pregrasp_pose(near_grasp).translation()).norm(), 1e-5);
  for (int j = 0; j < 7; ++j) {
    EXPECT_GE(details[0].q_grasp_rad[j], model.limits.q_min_rad[j]);
    EXPECT_LE(details[0].q_grasp_rad[j], model.limits.q_max_rad[j]);
  }
  // A base frame offset moves the far grasp into reach.
  options.base_from_world = make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1.0, 0.0, 0.2));
  EXPECT_EQ(reachable_grasps({far_grasp}, model, model.q_home_rad, options).size(), 1u);
}

}  // namespace
}  // namespace tasc
