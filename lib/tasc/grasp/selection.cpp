// Thinning (farthest point sampling), jaw flips, FR3 reachability and the least-rotation choice.
#include <algorithm>
#include <cmath>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/grasp/grasp.hpp"

namespace tasc {

double grasp_distance(const GraspCandidate& a, const GraspCandidate& b, double rotation_weight_m) {
  double d = (a.world_from_grasp.translation() - b.world_from_grasp.translation()).norm();
  if (rotation_weight_m != 0.0) {
    d += rotation_weight_m *
         geodesic_angle(a.world_from_grasp.linear(), b.world_from_grasp.linear());
  }
  return d;
}

std::vector<GraspCandidate> farthest_point_subset(const std::vector<GraspCandidate>& candidates,
                                                  std::size_t K, std::uint64_t seed,
                                                  double rotation_weight_m) {
  const std::size_t n = candidates.size();
  if (n == 0 || K == 0) return {};
  if (K >= n) return candidates;
  Rng rng(seed);
  std::vector<std::size_t> picked;
  picked.reserve(K);
  picked.push_back(static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(n) - 1)));
  // min_dist[i]: distance from candidate i to the nearest picked one (-1 once picked).
  std::vector<double> min_dist(n);
  for (std::size_t i = 0; i < n; ++i)
    min_dist[i] = grasp_distance(candidates[i], candidates[picked[0]], rotation_weight_m);
  min_dist[picked[0]] = -1.0;
  while (picked.size() < K) {
    std::size_t best = 0;
    double best_d = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (min_dist[i] > best_d) {  // strict: ties go to the lower index
        best_d = min_dist[i];
        best = i;
      }
    }
    picked.push_back(best);
    min_dist[best] = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (min_dist[i] < 0.0) continue;
      min_dist[i] =
          std::min(min_dist[i], grasp_distance(candidates[i], candidates[best], rotation_weight_m));
    }
  }
  std::vector<GraspCandidate> out;
  out.reserve(K);
  for (const std::size_t i : picked) out.push_back(candidates[i]);
  return out;
}

GraspCandidate jaw_flipped(const GraspCandidate& candidate) {
  GraspCandidate f = candidate;
  // Rotation by pi about the grasp's own z: x -> -x, y -> -y, z unchanged (exact, no trigonometry).
  f.world_from_grasp.linear().col(0) = -candidate.world_from_grasp.linear().col(0);
  f.world_from_grasp.linear().col(1) = -candidate.world_from_grasp.linear().col(1);
  f.flipped = !candidate.flipped;
  return f;
}

std::vector<GraspCandidate> with_jaw_flips(const std::vector<GraspCandidate>& candidates) {
  std::vector<GraspCandidate> out;
  out.reserve(2 * candidates.size());
  for (const auto& c : candidates) {
    if (c.flipped) {  // already a twin: keep as is, no double flip
      out.push_back(c);
      continue;
    }
    out.push_back(c);
    out.push_back(jaw_flipped(c));
  }
  return out;
}

Pose pregrasp_pose(const GraspCandidate& candidate, double pregrasp_distance_m) {
  Pose p = candidate.world_from_grasp;
  p.translation() -= pregrasp_distance_m * candidate.world_from_grasp.linear().col(2);
  return p;
}

std::vector<GraspCandidate> reachable_grasps(const std::vector<GraspCandidate>& candidates,
                                             const Fr3Model& model, const Vector7d& q_seed_rad,
                                             const ReachabilityOptions& options,
                                             std::vector<ReachableGrasp>* details) {
  options.ik.validate();
  std::vector<GraspCandidate> out;
  if (details) details->clear();
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Pose base_from_grasp = options.base_from_world * candidates[i].world_from_grasp;
    ReachableGrasp r;
    r.input_index = i;
    Vector7d seed = q_seed_rad;
    if (options.check_pregrasp) {
      const Pose base_from_pre =
          options.base_from_world * pregrasp_pose(candidates[i], options.pregrasp_distance_m);
      const auto pre = solve_inverse_kinematics(model, base_from_pre, q_seed_rad, options.ik);
      if (!pre.reachable) continue;
      r.q_pregrasp_rad = pre.q_rad;
      seed = pre.q_rad;
    }
    const auto grasp = solve_inverse_kinematics(model, base_from_grasp, seed, options.ik);
    if (!grasp.reachable) continue;
    r.q_grasp_rad = grasp.q_rad;
    out.push_back(candidates[i]);
    if (details) details->push_back(r);
  }
  return out;
}

GraspChoice choose_least_rotation(const std::vector<GraspCandidate>& candidates,
                                  const Eigen::Matrix3d& R_world_from_tcp) {
  GraspChoice choice;
  const Eigen::Quaterniond q_tcp(R_world_from_tcp);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Eigen::Quaterniond q(candidates[i].world_from_grasp.linear());
    // Geodesic angle = 2 acos |q1 . q2| (the authors' formula), evaluated as
    // 2 atan2(|vec(dq)|, |w(dq)|) with dq = q1^-1 q2, which keeps full precision near 0.
    const Eigen::Quaterniond dq = q_tcp.conjugate() * q;
    const double angle = 2.0 * std::atan2(dq.vec().norm(), std::fabs(dq.w()));
    if (angle < choice.rotation_rad) {
      choice.rotation_rad = angle;
      choice.index = i;
    }
  }
  return choice;
}

GraspChoice choose_reference(const std::vector<GraspCandidate>& candidates,
                             const Pose& world_from_tcp) {
  GraspChoice choice;
  if (candidates.empty()) return choice;
  std::size_t nearest = 0;
  double best = 1e300;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const double d =
        (candidates[i].world_from_grasp.translation() - world_from_tcp.translation()).norm();
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  const std::vector<GraspCandidate> pair = {candidates[nearest], jaw_flipped(candidates[nearest])};
  const GraspChoice local = choose_least_rotation(pair, world_from_tcp.linear());
  choice.index = 2 * nearest + local.index;
  choice.rotation_rad = local.rotation_rad;
  return choice;
}

}  // namespace tasc
