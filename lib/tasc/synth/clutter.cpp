// Cluttered placement with convex-hull footprints (Boost.Geometry: hulls, distances, containment).
#include "tasc/synth/clutter.hpp"

// Boost 1.74's rescale policy trips GCC 12's -Wmaybe-uninitialized inside the library.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/synth/generate.hpp"

namespace tasc {

namespace {

namespace bg = boost::geometry;
using Point2 = bg::model::d2::point_xy<double>;
using Polygon2 = bg::model::polygon<Point2>;
using MultiPoint2 = bg::model::multi_point<Point2>;

constexpr double kEdgeSampleStep_m = 0.002;  // nested: points along the child's edges
constexpr int kBisectionSteps = 40;          // touching slide: 2^-40 of the slide range

Eigen::Matrix3d yaw_rotation(double yaw_rad) {
  return Eigen::Matrix3d(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
}

// A base object on the table with its optional child, as one rigid unit in the base's frame.
struct Unit {
  std::size_t base = 0;
  std::optional<std::size_t> child;
  Pose base_from_child = Pose::Identity();
  std::vector<Eigen::Vector2d> outline;  // hull vertices in the base frame at yaw 0 (x, y)
  double radius_m = 0.0;                 // farthest outline point from the base origin
  double area_m2 = 0.0;
};

Polygon2 hull_of(const std::vector<Eigen::Vector2d>& points) {
  MultiPoint2 mp;
  for (const Eigen::Vector2d& p : points) bg::append(mp, Point2(p.x(), p.y()));
  Polygon2 hull;
  bg::convex_hull(mp, hull);
  return hull;
}

// The unit's hull on the table for a base origin (x, y) and yaw.
Polygon2 placed_hull(const Unit& u, const Eigen::Vector2d& origin, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(u.outline.size());
  for (const Eigen::Vector2d& p : u.outline)
    pts.emplace_back(origin.x() + c * p.x() - s * p.y(), origin.y() + s * p.x() + c * p.y());
  return hull_of(pts);
}

// The child's horizontal footprint points in the parent's frame.
void add_vertices_xy(const TriangleMesh& mesh, const Pose& frame_from_mesh,
                     std::vector<Eigen::Vector2d>& out) {
  for (const Eigen::Vector3d& v : mesh.vertices) out.push_back((frame_from_mesh * v).head<2>());
}

// Points of the mesh to keep above a support: the vertices and points every kEdgeSampleStep_m
// along each triangle edge.
std::vector<Eigen::Vector3d> surface_samples(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> pts = mesh.vertices;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d &a = mesh.vertices[t[k]], &b = mesh.vertices[t[(k + 1) % 3]];
      const int n = static_cast<int>(std::floor((b - a).norm() / kEdgeSampleStep_m));
      for (int i = 1; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<double>(i) / (n + 1)));
    }
  return pts;
}

// Rotation that stands a nested child in its parent: the child's axis that the library's
// relation (child, parent) aligns with the parent's up axis points up (sign as the constraint);
// upright (identity) when no relation says so.
Eigen::Matrix3d standing_rotation(const std::string& child_category,
                                  const std::string& parent_category) {
  for (const RelationRule& r : relation_rules()) {
    if (r.actor != child_category || r.target != parent_category) continue;
    for (const AxisConstraint& c : r.constraints) {
      if (c.target_axis != 2 || c.actor_axis == 2) continue;
      // Map child axis a onto world z * sign (a rotation about the axis orthogonal to both).
      Eigen::Vector3d from = Eigen::Vector3d::Zero();
      from[c.actor_axis] = 1.0;
      const Eigen::Vector3d to = c.sign * Eigen::Vector3d::UnitZ();
      return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
    }
  }
  return Eigen::Matrix3d::Identity();
}

// A stacked child's pose in its parent's frame: clearance above the parent's box top, centre
// within the middle half of the parent's box, random yaw.
Pose stacked_pose(const ObjectInstance& parent, const ObjectInstance& child, double clearance_m,
                  Rng& rng) {
  const double x = rng.uniform(-0.25, 0.25) * parent.size_m.x(),
               y = rng.uniform(-0.25, 0.25) * parent.size_m.y();
  const double z = 0.5 * parent.size_m.z() + clearance_m + 0.5 * child.size_m.z();
  return make_pose(yaw_rotation(rng.uniform(-kPi, kPi)), Eigen::Vector3d(x, y, z));
}

// A nested child's pose in its parent's frame (see clutter.hpp).
Pose nested_pose(const ObjectInstance& parent, const ObjectInstance& child, double clearance_m,
                 Rng& rng) {
  const Cavity& cavity = *parent.cavity;
  const Eigen::Matrix3d R =
      yaw_rotation(rng.uniform(-kPi, kPi)) * standing_rotation(child.category, parent.category);
  const std::vector<Eigen::Vector3d> samples = surface_samples(child.mesh);
  double child_radius = 0.0;
  for (const Eigen::Vector3d& p : samples)
    child_radius = std::max(child_radius, (R * p).head<2>().norm());
  const double opening = cavity.profile_rz.back().x();
  // Wider than the opening: centred, resting on the rim (a banana across a plate).
  const double room = std::max(0.0, opening - child_radius - clearance_m);
  const double r = room * std::sqrt(rng.uniform(0.0, 1.0)), phi = rng.uniform(-kPi, kPi);
  const Eigen::Vector2d xy = cavity.axis_object + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
  double z = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : samples) {
    const Eigen::Vector3d q = R * p;
    const double rho = (xy + q.head<2>() - cavity.axis_object).norm();
    z = std::max(z, cavity_floor_z(cavity, rho) + clearance_m - q.z());
  }
  return make_pose(R, Eigen::Vector3d(xy.x(), xy.y(), z));
}

// The units: every object that is nobody's child, with its child attached.
std::vector<Unit> make_units(const std::vector<ObjectInstance>& objects,
                             const std::vector<std::string>& names, const ClutterOptions& options,
                             Rng& rng) {
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < names.size(); ++i) index[names[i]] = i;
  std::map<std::size_t, std::pair<std::size_t, bool>> child_of;  // parent -> (child, nested)
  std::vector<bool> is_child(objects.size(), false);
  auto resolve = [&](const std::string& name, const char* flag) {
    const auto it = index.find(name);
    if (it == index.end()) throw UsageError(flag, "no object named '" + name + "' in the scene");
    return it->second;
  };
  for (const bool nested : {false, true}) {
    const char* flag = nested ? "--nest" : "--stack";
    for (const ClutterPair& p : nested ? options.nested : options.stacked) {
      const std::size_t c = resolve(p.child, flag), q = resolve(p.parent, flag);
      if (c == q) throw UsageError(flag, "'" + p.child + "' cannot rest on or in itself");
      if (is_child[c]) throw UsageError(flag, "'" + p.child + "' is the child of two pairs");
      if (child_of.count(q)) throw UsageError(flag, "'" + p.parent + "' already holds an object");
      if (nested && !objects[q].cavity)
        throw UsageError(flag, "'" + p.parent + "' (" + objects[q].category +
                                   ") is not hollow; containers: mug, cup, bowl, plate");
      is_child[c] = true;
      child_of[q] = {c, nested};
    }
  }
  for (const auto& [parent, child] : child_of)
    if (is_child[parent] || child_of.count(child.first))
      throw UsageError(child.second ? "--nest" : "--stack",
                       "'" + names[parent] + "' is both a child and a parent; pairs do not chain");

  std::vector<Unit> units;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (is_child[i]) continue;
    Unit u;
    u.base = i;
    add_vertices_xy(objects[i].mesh, Pose::Identity(), u.outline);
    const auto it = child_of.find(i);
    if (it != child_of.end()) {
      const auto [c, nested] = it->second;
      u.child = c;
      u.base_from_child = nested ? nested_pose(objects[i], objects[c], options.clearance_m, rng)
                                 : stacked_pose(objects[i], objects[c], options.clearance_m, rng);
      add_vertices_xy(objects[c].mesh, u.base_from_child, u.outline);
    }
    const Polygon2 hull = hull_of(u.outline);
    u.outline.clear();
    for (const Point2& p : hull.outer()) u.outline.emplace_back(p.x(), p.y());
    for (const Eigen::Vector2d& p : u.outline) u.radius_m = std::max(u.radius_m, p.norm());
    u.area_m2 = std::abs(bg::area(hull));
    units.push_back(std::move(u));
  }
  // Largest footprint first (stable: ties keep the input order).
  std::stable_sort(units.begin(), units.end(),
                   [](const Unit& a, const Unit& b) { return a.area_m2 > b.area_m2; });
  return units;
}

struct Placed {
  Eigen::Vector2d origin;
  double yaw_rad;
  Polygon2 hull;
};

// The base origin at which the unit, slid from the anchor's origin along `direction`, is `gap_m`
// from the anchor's hull (the first such point: bisection on the monotone hull distance).
Eigen::Vector2d slide_to_touch(const Unit& u, double yaw_rad, const Placed& anchor,
                               double anchor_radius_m, const Eigen::Vector2d& direction,
                               double gap_m) {
  double lo = 0.0, hi = anchor_radius_m + u.radius_m + gap_m + 0.01;
  for (int i = 0; i < kBisectionSteps; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (bg::distance(placed_hull(u, anchor.origin + mid * direction, yaw_rad), anchor.hull) >=
        gap_m)
      hi = mid;
    else
      lo = mid;
  }
  return anchor.origin + hi * direction;
}

}  // namespace

std::vector<Pose> place_clutter(const std::vector<ObjectInstance>& objects,
                                const std::vector<std::string>& names,
                                const PlacementOptions& region, const TableOptions& table,
                                const ClutterOptions& options, Rng& rng) {
  if (!(options.touching >= 0.0 && options.touching <= 1.0))
    throw UsageError("--touching",
                     "expected a probability in [0, 1], got " + format_double(options.touching));
  const std::vector<Unit> units = make_units(objects, names, options, rng);
  Polygon2 table_area;  // the table top shrunk by the inset
  {
    const double d = options.table_inset_m;
    bg::append(table_area.outer(), Point2(table.x_min_m + d, table.y_min_m + d));
    bg::append(table_area.outer(), Point2(table.x_min_m + d, table.y_max_m - d));
    bg::append(table_area.outer(), Point2(table.x_max_m - d, table.y_max_m - d));
    bg::append(table_area.outer(), Point2(table.x_max_m - d, table.y_min_m + d));
    bg::append(table_area.outer(), Point2(table.x_min_m + d, table.y_min_m + d));
    bg::correct(table_area);
  }
  const double o = region.max_overhang_m;
  std::string worst;
  for (int restart = 0; restart < std::max(1, region.restarts); ++restart) {
    std::vector<Placed> placed;  // in units order
    bool ok = true;
    for (const Unit& u : units) {
      bool found = false;
      for (int attempt = 0; attempt < region.attempts_per_object && !found; ++attempt) {
        const double yaw = rng.uniform(-kPi, kPi);
        Eigen::Vector2d origin(rng.uniform(region.x_min_m, region.x_max_m),
                               rng.uniform(region.y_min_m, region.y_max_m));
        std::optional<std::size_t> anchor;
        if (!placed.empty() && rng.uniform(0.0, 1.0) < options.touching) {
          anchor = static_cast<std::size_t>(
              rng.uniform_int(0, static_cast<std::int64_t>(placed.size()) - 1));
          const double a = rng.uniform(-kPi, kPi);
          const double gap = rng.uniform(options.touch_gap_min_m, options.touch_gap_max_m);
          origin = slide_to_touch(u, yaw, placed[*anchor], units[*anchor].radius_m,
                                  {std::cos(a), std::sin(a)}, gap);
        }
        if (origin.x() < region.x_min_m - o || origin.x() > region.x_max_m + o ||
            origin.y() < region.y_min_m - o || origin.y() > region.y_max_m + o)
          continue;
        Polygon2 hull = placed_hull(u, origin, yaw);
        if (!bg::within(hull, table_area)) continue;
        bool clear = true;
        for (std::size_t k = 0; k < placed.size() && clear; ++k)
          clear = bg::distance(hull, placed[k].hull) >=
                  (anchor && *anchor == k ? options.touch_gap_min_m : options.min_gap_m) - 1e-9;
        if (!clear) continue;
        placed.push_back({origin, yaw, std::move(hull)});
        found = true;
      }
      if (!found) {
        ok = false;
        worst = objects[u.base].category;
        break;
      }
    }
    if (!ok) continue;
    std::vector<Pose> poses(objects.size(), Pose::Identity());
    for (std::size_t k = 0; k < units.size(); ++k) {
      const ObjectInstance& base = objects[units[k].base];
      const Pose world_from_base =
          make_pose(yaw_rotation(placed[k].yaw_rad),
                    Eigen::Vector3d(placed[k].origin.x(), placed[k].origin.y(),
                                    region.table_height_m + 0.5 * base.size_m.z()));
      poses[units[k].base] = world_from_base;
      if (units[k].child) poses[*units[k].child] = world_from_base * units[k].base_from_child;
    }
    return poses;
  }
  throw InputError("placement", worst,
                   "cannot place " + std::to_string(objects.size()) +
                       " cluttered objects on the table x [" + format_double(table.x_min_m) + ", " +
                       format_double(table.x_max_m) + "] m, y [" + format_double(table.y_min_m) +
                       ", " + format_double(table.y_max_m) + "] m after " +
                       std::to_string(region.restarts) + " layouts of " +
                       std::to_string(region.attempts_per_object) +
                       " tries per object; use fewer or smaller objects or a larger table");
}

}  // namespace tasc
