// The only translation unit that includes CGAL's AABB tree for rendering (it compiles slowly).
#include "tasc/synth/render.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/parallel.hpp"

namespace tasc {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Triangle3 = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle3>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Kernel::Point_3 cgal_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Kernel::Vector_3 cgal_vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Light from above, slightly to the robot's left and from the front (unit, toward the light).
const Eigen::Vector3d kToLight = Eigen::Vector3d(0.35, 0.3, 1.0).normalized();
constexpr double kAmbient = 0.38, kDiffuse = 0.62;

// Deterministic hash of an integer lattice cell -> [0, 1).
double cell_noise(long i, long j) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^
                    (static_cast<std::uint64_t>(j) + 0x632BE59BD9B4E019ULL) * 0xC2B2AE3D27D4EB4FULL;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 29;
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// Light wood: planks 0.15 m wide along x, grain stripes with a slow wobble, per-plank tint.
Eigen::Vector3d table_albedo(double x, double y) {
  const long plank = static_cast<long>(std::floor(y / 0.15));
  const double tint = 0.92 + 0.12 * cell_noise(plank, 7);
  const double grain =
      0.5 + 0.5 * std::sin(2.0 * kPi * (y / 0.012 + 0.8 * std::sin(x / 0.21 + plank)));
  const double speck = cell_noise(static_cast<long>(std::floor(x / 0.004)),
                                  static_cast<long>(std::floor(y / 0.004)));
  const double gap = std::abs(y - 0.15 * std::round(y / 0.15)) < 0.0015 ? 0.7 : 1.0;
  const double k = tint * gap * (0.9 + 0.07 * grain + 0.03 * speck);
  return k * Eigen::Vector3d(205, 178, 138);
}

// Carpet: a warm and a cool dye in slow blotches (0.1 m scale), 1 cm tufts and 2 mm fibres.
Eigen::Vector3d carpet_albedo(double x, double y) {
  const double blotch =
      0.5 + 0.5 * std::sin(x / 0.07 + 2.0 * std::sin(y / 0.11)) * std::cos(y / 0.09 - x / 0.23);
  const double tuft = cell_noise(static_cast<long>(std::floor(x / 0.01)) + 1013,
                                 static_cast<long>(std::floor(y / 0.01)));
  const double fibre = cell_noise(static_cast<long>(std::floor(x / 0.002)),
                                  static_cast<long>(std::floor(y / 0.002)) + 77);
  const double k = 0.7 + 0.18 * tuft + 0.12 * fibre;
  return k *
         ((1.0 - blotch) * Eigen::Vector3d(150, 84, 66) + blotch * Eigen::Vector3d(70, 86, 128));
}

// The table slab's sides (world planes x = const or y = const, outward normals): the nearest one
// the ray enters between the table top and thickness_m below it, if any.
struct SideHit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
};
SideHit table_side_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& d, double table_z,
                       const TableOptions& table) {
  SideHit hit;
  const double lo[2] = {table.x_min_m, table.y_min_m}, hi[2] = {table.x_max_m, table.y_max_m};
  for (int axis = 0; axis < 2; ++axis)
    for (int side = 0; side < 2; ++side) {
      const double plane = side == 0 ? lo[axis] : hi[axis], outward = side == 0 ? -1.0 : 1.0;
      if (d[axis] * outward >= 0.0) continue;  // the ray leaves through this face, or runs along it
      const double t = (plane - origin[axis]) / d[axis];
      if (!(t > 0.0 && t < hit.t)) continue;
      const Eigen::Vector3d q = origin + t * d;
      const int other = 1 - axis;
      if (q.z() > table_z || q.z() < table_z - table.thickness_m || q[other] < lo[other] ||
          q[other] > hi[other])
        continue;
      hit.t = t;
      hit.normal = Eigen::Vector3d::Zero();
      hit.normal[axis] = outward;
    }
  return hit;
}

}  // namespace

std::string to_string(FloorLook look) { return look == FloorLook::carpet ? "carpet" : "plain"; }

FloorLook floor_look_from_string(const std::string& text, const std::string& field) {
  if (text == "plain") return FloorLook::plain;
  if (text == "carpet") return FloorLook::carpet;
  throw UsageError(field, "expected 'plain' or 'carpet', got '" + text + "'");
}

namespace {

// Every object's mesh in the world frame as one triangle soup, with each triangle's object index
// and unit normal (degenerate triangles dropped: no surface to hit).
struct TriangleSoup {
  std::vector<Triangle3> triangles;
  std::vector<int> owner;
  std::vector<Eigen::Vector3d> normals;
};

TriangleSoup world_triangles(const std::vector<SceneObject>& objects) {
  TriangleSoup soup;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const TriangleMesh mesh = objects[i].object.mesh.transformed(objects[i].world_from_object);
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                            &c = mesh.vertices[t[2]];
      const Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() <= 1e-14) continue;
      soup.triangles.emplace_back(cgal_point(a), cgal_point(b), cgal_point(c));
      soup.owner.push_back(static_cast<int>(i));
      soup.normals.push_back(n.normalized());
    }
  }
  return soup;
}

// What a camera ray sees first: its ray parameter (= depth, the ray's camera z is 1), surface
// albedo and normal, object label (0: table, floor, wall).
struct RayHit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d albedo = Eigen::Vector3d(92, 96, 104);  // background wall
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  int label = 0;
  bool hit = false;
};

void hit_objects(const Tree& tree, const TriangleSoup& soup,
                 const std::vector<SceneObject>& objects, const Eigen::Vector3d& origin,
                 const Eigen::Vector3d& d_world, RayHit& h) {
  if (soup.triangles.empty()) return;
  const Kernel::Ray_3 ray(cgal_point(origin), cgal_vector(d_world));
  const auto found = tree.first_intersection(ray);
  if (!found) return;
  const Kernel::Point_3* p = boost::get<Kernel::Point_3>(&found->first);
  if (p == nullptr) return;
  const Eigen::Vector3d p_world(p->x(), p->y(), p->z());
  const std::size_t tri = static_cast<std::size_t>(found->second - soup.triangles.begin());
  h.t = (p_world - origin).dot(d_world) / d_world.squaredNorm();
  const auto& c = objects[soup.owner[tri]].object.colour_rgb;
  h.albedo = Eigen::Vector3d(c[0], c[1], c[2]);
  h.normal = soup.normals[tri];
  h.label = soup.owner[tri] + 1;
  h.hit = true;
}

// The table top, its sides or the floor below, when nearer than what the ray hit so far.
void hit_table_or_floor(const Eigen::Vector3d& origin, const Eigen::Vector3d& d_world,
                        const RenderOptions& options, RayHit& h) {
  if (!(d_world.z() < 0.0)) return;
  const TableOptions& table = options.table;
  const double table_z = options.table_height_m, floor_z = table_z - table.floor_below_table_m;
  const double t_table = (table_z - origin.z()) / d_world.z();
  const Eigen::Vector3d p = origin + t_table * d_world;
  const bool on_table = t_table > 0.0 && p.x() >= table.x_min_m && p.x() <= table.x_max_m &&
                        p.y() >= table.y_min_m && p.y() <= table.y_max_m;
  const SideHit side = on_table || table.thickness_m <= 0.0
                           ? SideHit{}
                           : table_side_hit(origin, d_world, table_z, table);
  const bool on_side = side.t < std::numeric_limits<double>::infinity();
  const double t_plane = on_table  ? t_table
                         : on_side ? side.t
                                   : (floor_z - origin.z()) / d_world.z();
  if (!(t_plane > 0.0 && t_plane < h.t)) return;
  h.t = t_plane;
  const Eigen::Vector3d q = origin + t_plane * d_world;
  h.albedo = on_table  ? table_albedo(q.x(), q.y())
             : on_side ? 0.8 * table_albedo(q.x() + q.y(), q.z())  // end grain, darker
             : table.floor == FloorLook::carpet ? carpet_albedo(q.x(), q.y())
                                                : Eigen::Vector3d(70, 70, 74);
  h.normal = on_side ? side.normal : Eigen::Vector3d::UnitZ();
  h.label = 0;
  h.hit = true;
}

}  // namespace

// Ray casting, one camera ray per pixel: the nearest of the objects (CGAL AABB tree) and the
// table or floor, Lambert shading with ambient light and hard shadows toward kToLight.
RenderedView render_view(const std::vector<SceneObject>& objects, const CameraModel& camera,
                         const RenderOptions& options) {
  if (!camera.world_from_cam)
    throw InputError("<camera>", "world_from_cam", "the renderer needs the camera pose");
  if (camera.width_px <= 0 || camera.height_px <= 0)
    throw InputError("<camera>", "size", "expected a positive image size");
  const int W = camera.width_px, H = camera.height_px;

  const TriangleSoup soup = world_triangles(objects);
  Tree tree(soup.triangles.begin(), soup.triangles.end());
  tree.build();  // explicit: the tree is built lazily otherwise, which would race between threads

  const Pose& world_from_cam = *camera.world_from_cam;
  const Eigen::Vector3d origin = world_from_cam.translation();
  const double fx = camera.K(0, 0), fy = camera.K(1, 1), cx = camera.K(0, 2), cy = camera.K(1, 2);

  RenderedView view;
  view.rgb.width_px = W;
  view.rgb.height_px = H;
  view.rgb.rgb.assign(static_cast<std::size_t>(W) * H * 3, 0);
  view.depth_m.assign(static_cast<std::size_t>(W) * H, 0.0);
  view.labels.assign(static_cast<std::size_t>(W) * H, 0);

  auto in_shadow = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    if (soup.triangles.empty()) return false;
    const Kernel::Ray_3 ray(cgal_point(p + 1e-5 * n), cgal_vector(kToLight));
    return tree.do_intersect(ray);
  };

  parallel_for(static_cast<std::size_t>(H), options.threads, [&](std::size_t row) {
    const int v = static_cast<int>(row);
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d d_cam((u - cx) / fx, (v - cy) / fy, 1.0);  // z = 1: t = depth
      const Eigen::Vector3d d_world = world_from_cam.linear() * d_cam;
      RayHit h;
      hit_objects(tree, soup, objects, origin, d_world, h);
      hit_table_or_floor(origin, d_world, options, h);
      const std::size_t pix = static_cast<std::size_t>(v) * W + u;
      double shade = 0.85;  // unlit background
      if (h.hit) {
        if (h.normal.dot(d_world) > 0.0) h.normal = -h.normal;  // face the camera
        const Eigen::Vector3d p = origin + h.t * d_world;
        const double lambert = std::max(0.0, h.normal.dot(kToLight));
        shade = kAmbient + (lambert > 0.0 && !in_shadow(p, h.normal) ? kDiffuse * lambert : 0.0);
        view.depth_m[pix] = h.t;
        view.labels[pix] = static_cast<std::uint16_t>(h.label);
      }
      for (int k = 0; k < 3; ++k)
        view.rgb.rgb[pix * 3 + k] =
            static_cast<std::uint8_t>(std::clamp(std::lround(h.albedo[k] * shade), 0L, 255L));
    }
  });
  return view;
}

}  // namespace tasc
