#pragma once
// Area-weighted uniform samples on a mesh surface, seeded: the point clouds of the grasp tests
// and benchmarks (an independent "sensor" with full coverage, no renderer).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/synth/object_library.hpp"

namespace tasc::test {

inline Eigen::Matrix3Xd sample_surface(const TriangleMesh& mesh, int n, std::uint64_t seed) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    total += 0.5 * (mesh.vertices[static_cast<std::size_t>(t[1])] - a)
                       .cross(mesh.vertices[static_cast<std::size_t>(t[2])] - a)
                       .norm();
    cumulative.push_back(total);
  }
  Rng rng(seed);
  Eigen::Matrix3Xd pts(3, n);
  for (int i = 0; i < n; ++i) {
    const double r = rng.uniform(0.0, total);
    const auto k = static_cast<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin());
    const auto& t = mesh.triangles[std::min(k, mesh.triangles.size() - 1)];
    const double s = std::sqrt(rng.uniform()), u = rng.uniform();
    pts.col(i) = (1 - s) * mesh.vertices[static_cast<std::size_t>(t[0])] +
                 s * (1 - u) * mesh.vertices[static_cast<std::size_t>(t[1])] +
                 s * u * mesh.vertices[static_cast<std::size_t>(t[2])];
  }
  return pts;
}

}  // namespace tasc::test
