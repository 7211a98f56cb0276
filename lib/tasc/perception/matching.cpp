// Named hints (a VLM's boxes or points) -> grounded objects: optimal one-to-one assignment
// (Hungarian algorithm) over gated costs.
#include <algorithm>
#include <cmath>
#include <limits>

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

// Minimum-cost assignment of every row to a distinct column (rows <= cols), O(n^2 m).
std::vector<int> hungarian(const std::vector<std::vector<double>>& cost) {
  const std::size_t n = cost.size(), m = cost.empty() ? 0 : cost[0].size();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<std::size_t> p(m + 1, 0), way(m + 1, 0);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = p[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= m; ++j)
        if (!used[j]) {
          const double cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
          if (cur < minv[j]) {
            minv[j] = cur;
            way[j] = j0;
          }
          if (minv[j] < delta) {
            delta = minv[j];
            j1 = j;
          }
        }
      for (std::size_t j = 0; j <= m; ++j)
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(n, -1);
  for (std::size_t j = 1; j <= m; ++j)
    if (p[j] != 0) row_to_col[p[j] - 1] = static_cast<int>(j - 1);
  return row_to_col;
}

}  // namespace

std::vector<int> match_named_objects(const std::vector<NamedHint>& hints, const std::vector<GroundedObject>& objects,
                                     const MatchOptions& options) {
  std::vector<int> out(hints.size(), -1);
  if (hints.empty() || objects.empty()) return out;
  // Inadmissible pairs get a cost larger than any sum of admissible ones, so the optimum first
  // maximises the number of admissible matches, then minimises their total cost.
  const std::size_t nh = hints.size(), no = objects.size();
  std::vector<std::vector<double>> cost(nh, std::vector<double>(no, 0.0));
  std::vector<std::vector<char>> ok(nh, std::vector<char>(no, 0));
  double max_admissible = 0.0;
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
      if (ok[h][k]) max_admissible = std::max(max_admissible, cost[h][k]);
    }
  const double big = (max_admissible + 1.0) * static_cast<double>(nh + no + 1);
  for (std::size_t h = 0; h < nh; ++h)
    for (std::size_t k = 0; k < no; ++k)
      if (!ok[h][k]) cost[h][k] = big;
  std::vector<int> assign;
  if (nh <= no) {
    assign = hungarian(cost);
  } else {  // more hints than objects: assign objects to hints
    std::vector<std::vector<double>> t(no, std::vector<double>(nh));
    for (std::size_t h = 0; h < nh; ++h)
      for (std::size_t k = 0; k < no; ++k) t[k][h] = cost[h][k];
    const std::vector<int> obj_to_hint = hungarian(t);
    assign.assign(nh, -1);
    for (std::size_t k = 0; k < no; ++k)
      if (obj_to_hint[k] >= 0) assign[static_cast<std::size_t>(obj_to_hint[k])] = static_cast<int>(k);
  }
  for (std::size_t h = 0; h < nh; ++h)
    if (assign[h] >= 0 && ok[h][static_cast<std::size_t>(assign[h])]) out[h] = assign[h];
  return out;
}

}  // namespace tasc
