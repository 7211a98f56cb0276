#include "tasc/synth/placement.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

namespace {

Eigen::Matrix2d rot2(double yaw) {
  Eigen::Matrix2d R;
  R << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return R;
}

std::array<Eigen::Vector2d, 4> corners(const Footprint& f) {
  const Eigen::Matrix2d R = rot2(f.yaw_rad);
  const Eigen::Vector2d h = f.half_extents_m;
  return {f.centre_m + R * Eigen::Vector2d(h.x(), h.y()),
          f.centre_m + R * Eigen::Vector2d(-h.x(), h.y()),
          f.centre_m + R * Eigen::Vector2d(-h.x(), -h.y()),
          f.centre_m + R * Eigen::Vector2d(h.x(), -h.y())};
}

Footprint grown(Footprint f, double by) {
  f.half_extents_m += Eigen::Vector2d::Constant(by);
  return f;
}

}  // namespace

Footprint footprint_of(const ObjectInstance& object, const Pose& world_from_object) {
  Footprint f;
  f.centre_m = world_from_object.translation().head<2>();
  const Eigen::Vector3d x_world = world_from_object.linear().col(0);
  f.yaw_rad = std::atan2(x_world.y(), x_world.x());
  f.half_extents_m = 0.5 * object.size_m.head<2>();
  return f;
}

bool footprints_overlap(const Footprint& a, const Footprint& b) {
  const auto ca = corners(a), cb = corners(b);
  for (const Footprint* f : {&a, &b}) {
    const Eigen::Matrix2d R = rot2(f->yaw_rad);
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d axis = R.col(k);
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (const auto& p : ca) {
        amin = std::min(amin, axis.dot(p));
        amax = std::max(amax, axis.dot(p));
      }
      for (const auto& p : cb) {
        bmin = std::min(bmin, axis.dot(p));
        bmax = std::max(bmax, axis.dot(p));
      }
      if (amax < bmin || bmax < amin) return false;  // separating axis found
    }
  }
  return true;
}

std::vector<Pose> place_objects(const std::vector<ObjectInstance>& objects,
                                const PlacementOptions& options, Rng& rng) {
  const std::size_t n = objects.size();
  // Largest footprint first: they are the hardest to fit once the table fills up. Ties keep the
  // input order (stable), so the order is deterministic.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return objects[a].size_m.x() * objects[a].size_m.y() >
           objects[b].size_m.x() * objects[b].size_m.y();
  });

  const double half_margin = 0.5 * options.margin_m;
  std::string worst;
  for (int restart = 0; restart < std::max(1, options.restarts); ++restart) {
    std::vector<Pose> poses(n, Pose::Identity());
    std::vector<Footprint> placed;
    bool ok = true;
    for (std::size_t idx : order) {
      const ObjectInstance& obj = objects[idx];
      bool found = false;
      for (int attempt = 0; attempt < options.attempts_per_object && !found; ++attempt) {
        const double yaw = rng.uniform(-kPi, kPi);
        const double x = rng.uniform(options.x_min_m, options.x_max_m);
        const double y = rng.uniform(options.y_min_m, options.y_max_m);
        Footprint f{{x, y}, yaw, 0.5 * obj.size_m.head<2>()};
        const Footprint g = grown(f, half_margin);
        bool inside = true;
        const double o = options.max_overhang_m;
        for (const auto& c : corners(f))
          inside = inside && c.x() >= options.x_min_m - o && c.x() <= options.x_max_m + o &&
                   c.y() >= options.y_min_m - o && c.y() <= options.y_max_m + o;
        if (!inside) continue;
        bool clear = true;
        for (const Footprint& other : placed)
          if (footprints_overlap(g, grown(other, half_margin))) {
            clear = false;
            break;
          }
        for (const Footprint& other : options.keep_out)
          if (clear && footprints_overlap(g, grown(other, half_margin))) {
            clear = false;
            break;
          }
        if (!clear) continue;
        placed.push_back(f);
        poses[idx] =
            make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                      Eigen::Vector3d(x, y, options.table_height_m + 0.5 * obj.size_m.z()));
        found = true;
      }
      if (!found) {
        ok = false;
        worst = obj.category;
        break;
      }
    }
    if (ok) return poses;
  }
  throw InputError(
      "placement", worst,
      "cannot place " + std::to_string(n) + " objects without overlap in the region x [" +
          format_double(options.x_min_m) + ", " + format_double(options.x_max_m) + "] m, y [" +
          format_double(options.y_min_m) + ", " + format_double(options.y_max_m) +
          "] m with margin " + format_double(options.margin_m) + " m after " +
          std::to_string(options.restarts) + " layouts of " +
          std::to_string(options.attempts_per_object) +
          " tries per object; use fewer or smaller objects");
}

}  // namespace tasc
