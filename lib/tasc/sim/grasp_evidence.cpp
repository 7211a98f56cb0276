#include "tasc/sim/grasp_evidence.hpp"

#include <algorithm>
#include <cmath>

#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {
namespace {

constexpr double kRoundOutlineRatio = 0.15;   // in-plane extents this close: a round outline
constexpr double kSlabStep_m = 0.02;          // stations along a lying object's major axis
constexpr int kMinSlabPoints = 10;            // points a station needs to measure its width
constexpr double kUprightMinHeight_m = 0.05;  // taller than this: an upright object, side grasps
constexpr int kSideDirections = 12;        // approaches around an upright object (30 degrees apart)
constexpr double kWidthPercentile = 0.02;  // robust width: 2nd to 98th percentile of the points

Eigen::Vector3d horizontal(const Eigen::Vector3d& v) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  return (v - v.dot(up) * up).normalized();
}

GraspCandidate candidate(const Eigen::Vector3d& y, const Eigen::Vector3d& z,
                         const Eigen::Vector3d& p, double width, const std::string& object) {
  Eigen::Matrix3d R;
  R << y.cross(z), y, z;
  GraspCandidate c;
  c.world_from_grasp = make_pose(R, p);
  c.width_m = width;
  c.score = 0.5;
  c.object = object;
  return c;
}

}  // namespace

std::vector<GraspCandidate> slab_grasps(const GraphNode& node, const Eigen::Matrix3Xd& points_world,
                                        const FrankaHandModel& hand) {
  std::vector<GraspCandidate> out;
  if (points_world.cols() < kMinSlabPoints) return out;
  const Eigen::Vector3d a0 = horizontal(node.axes_world.col(0)),
                        a1 = Eigen::Vector3d::UnitZ().cross(a0);
  // Stations over the middle half of the major axis (as box_grasps), the centre first: a method
  // that has to choose among equally good grasps takes the one nearest the middle.
  const double half = 0.25 * node.extents_m.x();
  const double fits = hand.max_opening_m - 2.0 * hand.clearance_m;
  std::vector<double> stations = {0.0};
  for (double s = kSlabStep_m; s <= half; s += kSlabStep_m) {
    stations.push_back(s);
    stations.push_back(-s);
  }
  for (const double s : stations) {
    double lo = 1e9, hi = -1e9, top = -1e9;
    int n = 0;
    for (Eigen::Index k = 0; k < points_world.cols(); ++k) {
      const Eigen::Vector3d d = points_world.col(k) - node.centre_world;
      if (!d.allFinite() || std::abs(d.dot(a0) - s) > 0.5 * kSlabStep_m) continue;
      lo = std::min(lo, d.dot(a1));
      hi = std::max(hi, d.dot(a1));
      top = std::max(top, points_world(2, k));
      ++n;
    }
    const double width = hi - lo;
    if (n < kMinSlabPoints || width > fits || width < 0.004) continue;
    Eigen::Vector3d p = node.centre_world + s * a0 + 0.5 * (lo + hi) * a1;
    p.z() = top - std::min(0.5 * width, hand.pad_length_m);  // a round cross-section: its axis
    out.push_back(candidate(a1, -Eigen::Vector3d::UnitZ(), p, width, node.id));
  }
  return out;
}

std::vector<GraspCandidate> side_grasps(const GraphNode& node, const Eigen::Matrix3Xd& points_world,
                                        const FrankaHandModel& hand) {
  std::vector<GraspCandidate> out;
  const Eigen::Vector3d a0 = horizontal(node.axes_world.col(0)), up = Eigen::Vector3d::UnitZ(),
                        a1 = up.cross(a0);
  std::vector<Eigen::Vector3d> offsets;  // horizontal offsets of the points from the centre
  for (Eigen::Index k = 0; k < points_world.cols(); ++k)
    if (points_world.col(k).allFinite()) {
      Eigen::Vector3d d = points_world.col(k) - node.centre_world;
      d.z() = 0.0;
      offsets.push_back(d);
    }
  if (static_cast<int>(offsets.size()) < kMinSlabPoints ||
      !(node.extents_m.z() > kUprightMinHeight_m))
    return out;
  // Robust extents (2nd to 98th percentile of the points: depth-noise outliers inflate the box).
  std::vector<double> along(offsets.size());
  const auto percentile = [&](double q) {
    return along[static_cast<std::size_t>(q * static_cast<double>(along.size() - 1))];
  };
  for (int k = 0; k < kSideDirections; ++k) {
    const double a = 2.0 * kPi * k / kSideDirections;
    const Eigen::Vector3d z = std::cos(a) * a0 + std::sin(a) * a1,  // approach, through the axis
        y = up.cross(z);                                            // closing line
    // The jaws must span the object across the closing line, and the part of the object on the
    // palm's side of the TCP must fit between the fingers (else the palm meets it first): a
    // drawer front is narrow across its thickness but too deep along its width, and too wide
    // across it; a mug's handle makes the width through it too large.
    for (std::size_t i = 0; i < offsets.size(); ++i) along[i] = offsets[i].dot(y);
    std::sort(along.begin(), along.end());
    const double width = percentile(1.0 - kWidthPercentile) - percentile(kWidthPercentile);
    for (std::size_t i = 0; i < offsets.size(); ++i) along[i] = -offsets[i].dot(z);
    std::sort(along.begin(), along.end());
    const double palm_side_m = percentile(1.0 - kWidthPercentile);
    if (width > hand.max_opening_m || palm_side_m > hand.finger_length_m) continue;
    out.push_back(candidate(y, z, node.centre_world, width, node.id));
  }
  return out;
}

std::vector<GraspCandidate> rim_pinch_grasps(const GraphNode& node, int count,
                                             const FrankaHandModel& hand) {
  std::vector<GraspCandidate> out;
  const Eigen::Vector3d& e = node.extents_m;
  if (count < 1 || !(e.y() > hand.max_opening_m) || !(e.z() > 0.0) || e.z() > hand.max_opening_m)
    return out;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const auto in_plane = [&](const Eigen::Vector3d& v) { return (v - v.dot(up) * up).normalized(); };
  const Eigen::Vector3d a0 = in_plane(node.axes_world.col(0)), a1 = up.cross(a0);
  const double top = node.centre_world.z() + 0.5 * e.z();
  const double inset = 0.5 * hand.pad_length_m, below_top = 0.5 * hand.pad_width_m;
  const double pinch = std::min(e.z(), hand.max_opening_m - 2.0 * hand.clearance_m);
  std::vector<std::pair<Eigen::Vector3d, double>>
      edges;  // outward direction, centre-to-edge distance
  if (std::abs(e.x() - e.y()) <= kRoundOutlineRatio * e.x()) {
    for (int k = 0; k < count; ++k) {
      const double a = 2.0 * kPi * k / count;
      edges.emplace_back(std::cos(a) * a0 + std::sin(a) * a1, 0.25 * (e.x() + e.y()));
    }
  } else {
    edges = {{a0, 0.5 * e.x()}, {-a0, 0.5 * e.x()}, {a1, 0.5 * e.y()}, {-a1, 0.5 * e.y()}};
  }
  for (const auto& [d, r] : edges) {
    const Eigen::Vector3d z = -d, y = up, x = y.cross(z);  // approach inward, jaws vertical
    Eigen::Matrix3d R;
    R << x, y, z;
    Eigen::Vector3d p = node.centre_world + (r - inset) * d;
    p.z() = top - below_top;
    GraspCandidate c;
    c.world_from_grasp = make_pose(R, p);
    c.width_m = pinch;
    c.score = 0.5;
    c.object = node.id;
    out.push_back(c);
  }
  return out;
}

std::string ungraspable_reason(const GraphNode& node, const FrankaHandModel& hand) {
  const Eigen::Vector3d& e = node.extents_m;
  if (e.y() <= hand.max_opening_m) return "";
  if (e.z() <= hand.max_opening_m) return "";
  return "wider than the hand opens (" + format_fixed(e.y(), 3) + " m > " +
         format_fixed(hand.max_opening_m, 3) + " m) in every in-plane direction and taller (" +
         format_fixed(e.z(), 3) + " m) than an edge pinch can hold";
}

std::vector<NodeGraspEvidence> check_grasps_against_world(
    const InteractionGraph& graph, const std::vector<std::vector<GraspCandidate>>& node_grasps,
    const std::vector<std::string>& node_for_object, const KinematicWorld& world) {
  std::vector<NodeGraspEvidence> out;
  for (std::size_t n = 0; n < graph.nodes.size(); ++n) {
    NodeGraspEvidence ev;
    ev.node = graph.nodes[n].id;
    int object = -1;
    for (std::size_t o = 0; o < node_for_object.size(); ++o)
      if (node_for_object[o] == ev.node) object = static_cast<int>(o);
    if (object >= 0) ev.object = world.objects()[static_cast<std::size_t>(object)].name;
    ev.candidates = n < node_grasps.size() ? node_grasps[n].size() : 0;
    if (ev.candidates == 0) {
      ev.reason = ungraspable_reason(graph.nodes[n]);
      if (ev.reason.empty())
        ev.reason = "no antipodal, top-down or pinch candidate was found on its points";
    }
    for (std::size_t k = 0; k < ev.candidates; ++k) {
      const auto g = world.matching_grasp(node_grasps[n][k].world_from_grasp);
      ev.world_accepts += g && static_cast<int>(g->object) == object ? 1 : 0;
    }
    out.push_back(std::move(ev));
  }
  return out;
}

}  // namespace tasc
