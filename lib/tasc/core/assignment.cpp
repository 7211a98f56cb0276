#include "tasc/core/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tasc {

std::vector<int> optimal_assignment(const std::vector<std::vector<double>>& cost,
                                    double forbidden) {
  // Square-padded Hungarian algorithm (potentials, O(n^3)); forbidden pairs cost a large constant
  // and are dropped from the answer afterwards.
  const std::size_t rows = cost.size();
  std::size_t cols = 0;
  for (const auto& r : cost) cols = std::max(cols, r.size());
  const std::size_t n = std::max(rows, cols);
  if (n == 0) return {};
  const double big = 1e6 * (1.0 + [&] {
                       double m = 0.0;
                       for (const auto& r : cost)
                         for (double c : r)
                           if (c < forbidden) m = std::max(m, std::abs(c));
                       return m;
                     }());
  auto at = [&](std::size_t i, std::size_t j) {
    if (i >= rows || j >= cost[i].size()) return 0.0;  // padding
    return cost[i][j] >= forbidden ? big : cost[i][j];
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0);
  std::vector<std::size_t> p(n + 1, 0), way(n + 1, 0);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<bool> used(n + 1, false);
    do {
      used[j0] = true;
      const std::size_t i0 = p[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = at(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> result(rows, -1);
  for (std::size_t j = 1; j <= n; ++j) {
    const std::size_t i = p[j];
    if (i >= 1 && i <= rows && j - 1 < cost[i - 1].size() && cost[i - 1][j - 1] < forbidden) {
      result[i - 1] = static_cast<int>(j - 1);
    }
  }
  return result;
}

}  // namespace tasc
