// Option axes = "obb": CGAL's optimal oriented bounding box (kept alone in this file: the header
// takes tens of seconds to compile). Seeded: CGAL otherwise seeds its search from the clock.
#include <CGAL/Aff_transformation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/optimal_bounding_box.h>

#include <algorithm>
#include <array>
#include <limits>

#include "tasc/core/error.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

ObjectFrame obb_frame(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& up_world,
                      std::uint64_t seed, const std::string& source) {
  if (points_world.cols() < 4)
    throw InputError(source, "points",
                     "the oriented bounding box needs at least 4 points, got " +
                         std::to_string(points_world.cols()));
  std::vector<Kernel::Point_3> pts;
  pts.reserve(static_cast<std::size_t>(points_world.cols()));
  for (Eigen::Index i = 0; i < points_world.cols(); ++i)
    pts.emplace_back(points_world(0, i), points_world(1, i), points_world(2, i));
  CGAL::Aff_transformation_3<Kernel> box_from_world;
  CGAL::oriented_bounding_box(
      pts, box_from_world,
      CGAL::parameters::random_seed(static_cast<unsigned>(seed & 0x7fffffffu)));
  // Rows of the rotation = the box axes in world coordinates.
  std::array<Eigen::Vector3d, 3> axis;
  for (int r = 0; r < 3; ++r)
    axis[static_cast<std::size_t>(r)] = Eigen::Vector3d(CGAL::to_double(box_from_world.m(r, 0)),
                                                        CGAL::to_double(box_from_world.m(r, 1)),
                                                        CGAL::to_double(box_from_world.m(r, 2)))
                                            .normalized();
  std::array<double, 3> lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (Eigen::Index i = 0; i < points_world.cols(); ++i)
    for (std::size_t k = 0; k < 3; ++k) {
      const double s = axis[k].dot(points_world.col(i));
      lo[k] = std::min(lo[k], s);
      hi[k] = std::max(hi[k], s);
    }
  // TASC order: the box axis closest to up becomes axis 2 (pointing up); of the other two, the
  // longer is axis 0 (sign rule), axis 1 = axis 2 x axis 0.
  std::size_t k2 = 0;
  for (std::size_t k = 1; k < 3; ++k)
    if (std::abs(axis[k].dot(up_world)) > std::abs(axis[k2].dot(up_world))) k2 = k;
  std::size_t ka = (k2 + 1) % 3, kb = (k2 + 2) % 3;
  if (hi[kb] - lo[kb] > hi[ka] - lo[ka]) std::swap(ka, kb);
  ObjectFrame f;
  const Eigen::Vector3d a2 = axis[k2].dot(up_world) >= 0.0 ? axis[k2] : Eigen::Vector3d(-axis[k2]);
  const Eigen::Vector3d a0 = canonical_sign(axis[ka]);
  f.axes.col(0) = a0;
  f.axes.col(1) = a2.cross(a0);
  f.axes.col(2) = a2;
  const std::array<std::size_t, 3> order{ka, kb, k2};
  f.centre = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < 3; ++k) {
    f.extents(static_cast<Eigen::Index>(k)) = hi[order[k]] - lo[order[k]];
    f.centre += 0.5 * (lo[order[k]] + hi[order[k]]) * axis[order[k]];
  }
  return f;
}

}  // namespace tasc::perception_detail
