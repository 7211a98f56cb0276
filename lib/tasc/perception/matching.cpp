// Named hints (a VLM's boxes or points) -> grounded objects: optimal one-to-one assignment
// (tasc::optimal_assignment, Hungarian) over gated costs.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tasc/core/assignment.hpp"
#include "tasc/perception/grounding.hpp"

namespace tasc {

namespace {

double iou(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  // Pixel boxes with inclusive integer corners would add 1; hints are continuous, so plain areas.
  const double iw = std::min(a(2), b(2)) - std::max(a(0), b(0));
  const double ih = std::min(a(3), b(3)) - std::max(a(1), b(1));
  if (iw <= 0.0 || ih <= 0.0) return 0.0;
  const double inter = iw * ih;
  const double area_a = (a(2) - a(0)) * (a(3) - a(1)), area_b = (b(2) - b(0)) * (b(3) - b(1));
  const double uni = area_a + area_b - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

}  // namespace

std::vector<int> match_named_objects(const std::vector<NamedHint>& hints,
                                     const std::vector<GroundedObject>& objects,
                                     const MatchOptions& options) {
  std::vector<int> out(hints.size(), -1);
  if (hints.empty() || objects.empty()) return out;
  const std::size_t nh = hints.size(), no = objects.size();
  std::vector<std::vector<double>> cost(nh, std::vector<double>(no, 0.0));
  std::vector<std::vector<char>> ok(nh, std::vector<char>(no, 0));
  for (std::size_t h = 0; h < nh; ++h)
    for (std::size_t k = 0; k < no; ++k) {
      const NamedHint& hint = hints[h];
      const GroundedObject& obj = objects[k];
      if (hint.box_px) {
        const double overlap = iou(*hint.box_px, obj.box_px);
        ok[h][k] = overlap >= options.min_iou;
        cost[h][k] = 1.0 - overlap;
      } else if (hint.point_px) {
        const Eigen::Vector2d& pt = *hint.point_px;
        const double d = (pt - obj.centroid_px).norm();
        const double m = options.box_margin_px;
        const bool inside = pt.x() >= obj.box_px(0) - m && pt.x() <= obj.box_px(2) + m &&
                            pt.y() >= obj.box_px(1) - m && pt.y() <= obj.box_px(3) + m;
        ok[h][k] = inside || d <= options.max_point_distance_px;
        cost[h][k] = d / std::max(options.max_point_distance_px, 1e-9);
      }
    }
  // Inadmissible pairs are forbidden; optimal_assignment maximises the number of admissible
  // matches first, then minimises their total cost.
  const double forbidden = std::numeric_limits<double>::infinity();
  for (std::size_t h = 0; h < nh; ++h)
    for (std::size_t k = 0; k < no; ++k)
      if (!ok[h][k]) cost[h][k] = forbidden;
  const std::vector<int> assign = optimal_assignment(cost, forbidden);
  for (std::size_t h = 0; h < nh; ++h)
    if (assign[h] >= 0 && ok[h][static_cast<std::size_t>(assign[h])]) out[h] = assign[h];
  return out;
}

}  // namespace tasc
