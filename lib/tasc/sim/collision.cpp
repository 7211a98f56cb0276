// Collision checks of the replay world with CGAL's AABB tree (kept in this file: the CGAL headers
// are heavy). Definitions (docs/replay.md "Collisions"):
//   hand box   contact iff the box shrunk by the tolerance on every side meets the object's solid:
//              one of its 12 triangles intersects a counted mesh triangle (exact), a counted mesh
//              vertex lies inside it, or its centre lies inside the closed mesh
//   held mesh  the surfaces are tested for intersection (exact); where they intersect, the depth
//              is sampled: a point of either surface (grid of spacing kDepthSampleSpacing_m on the
//              triangles in the overlap) inside the other solid and farther than the tolerance
//              from its surface is a contact. Without intersection, one solid inside the other is
//   table      the plane z = 0: a box corner or a held vertex below -tolerance
// "Counted" excludes the target's exempt triangles in the final stage (collision_rule.hpp).
#include "tasc/sim/collision.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "tasc/core/math_constants.hpp"
#include "tasc/sim/task_check.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Ray = Kernel::Ray_3;
using Triangles = std::vector<Triangle>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
using Mesh = CGAL::Surface_mesh<Point>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, Kernel>;

// Grid spacing of the depth samples where a held surface crosses another: half the tolerance, so
// the sampled depth is within the tolerance of the deepest point of the crossing.
constexpr double kDepthSampleSpacing_m = kContactTolerance_m / 2.0;
// A target triangle is "top" when its outward normal is within 70 degrees of the target's up
// axis: flat tops, a plate's floor and the inner slope of its rim (57 degrees), a mug's rim and
// floor; side walls (90 degrees) and undersides are not.
const double kTopFacingMinCos = std::cos(70.0 * kPi / 180.0);

Point to_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

Eigen::AlignedBox3d box_of(const std::array<Eigen::Vector3d, 3>& t) {
  Eigen::AlignedBox3d b(t[0]);
  b.extend(t[1]);
  b.extend(t[2]);
  return b;
}

// Grid points of spacing <= h on a triangle (vertices included).
template <typename Visit>
bool any_sample(const std::array<Eigen::Vector3d, 3>& t, double h, const Visit& visit) {
  const double longest =
      std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
  const int n = std::max(1, static_cast<int>(std::ceil(longest / h)));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const Eigen::Vector3d p = t[0] + (static_cast<double>(i) / n) * (t[1] - t[0]) +
                                (static_cast<double>(j) / n) * (t[2] - t[0]);
      if (visit(p)) return true;
    }
  return false;
}

}  // namespace

const char* to_string(ContactExemption e) {
  switch (e) {
    case ContactExemption::kNone:
      return "none";
    case ContactExemption::kTargetTopAndInterior:
      return "target_top_and_interior";
    case ContactExemption::kTarget:
      return "target";
  }
  return "none";
}

std::vector<HandBox> franka_hand_boxes(const FrankaHandModel& hand, double left_inner_m,
                                       double right_inner_m) {
  std::vector<HandBox> boxes = hand_boxes(hand, 0.0);  // fingers' inner faces at +-clearance
  const auto shift = [&](HandBox& b, double dy) {
    b.lo_grasp.y() += dy;
    b.hi_grasp.y() += dy;
  };
  shift(boxes[0], -(right_inner_m - hand.clearance_m));  // grasp.hpp: boxes[0] is on -y
  shift(boxes[1], left_inner_m - hand.clearance_m);
  return {boxes[1], boxes[0], boxes[2]};
}

// One object's geometry in its own frame.
struct ObjectShape {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<Eigen::Vector3d, 3>> triangles;
  Triangles all;             // CGAL copies of `triangles`, same order
  Tree tree;                 // over `all`
  std::vector<char> exempt;  // per triangle: exempt in the final stage
  Triangles counted;         // the non-exempt triangles (== all when nothing is exempt)
  Tree counted_tree;
  std::vector<char> counted_vertex;  // vertex of a counted triangle
  Eigen::AlignedBox3d box;
  Mesh mesh;
  std::unique_ptr<Side> side;  // null when the mesh is not a closed triangle mesh
  bool has_exempt = false;

  // Closed solid contains p (object frame); false for an open mesh.
  bool inside(const Eigen::Vector3d& p) const {
    return side && box.contains(p) && (*side)(to_point(p)) == CGAL::ON_BOUNDED_SIDE;
  }
  // p is farther than `t` from the surface, inside, and (when `use_exempt`) not nearest an exempt
  // triangle.
  bool deep(const Eigen::Vector3d& p, double t, bool use_exempt) const {
    if (!box.contains(p)) return false;
    const auto closest = tree.closest_point_and_primitive(to_point(p));
    if ((to_eigen(closest.first) - p).squaredNorm() <= t * t) return false;
    if (use_exempt && exempt[static_cast<std::size_t>(closest.second - all.begin())]) return false;
    return inside(p);
  }
};

struct CollisionChecker::Impl {
  std::vector<std::unique_ptr<ObjectShape>> shapes;
};

namespace {

// Marks the target's exempt triangles: upward-facing ones, and the inside of its opening (facing
// the axis through the rim centre, within the rim's inner radius).
void mark_exempt(ObjectShape& s, double tolerance_m) {
  const ObjectGeometry g = mesh_geometry(TriangleMesh{s.vertices, {}}, Pose::Identity());
  const Eigen::Vector2d axis = g.top_centre_world.head<2>();
  double inner_rim = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : s.vertices)
    if (v.z() >= g.top_z - tolerance_m)
      inner_rim = std::min(inner_rim, (v.head<2>() - axis).norm());
  for (std::size_t i = 0; i < s.triangles.size(); ++i) {
    const auto& t = s.triangles[i];
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
    const Eigen::Vector3d c = (t[0] + t[1] + t[2]) / 3.0;
    const Eigen::Vector2d radial = c.head<2>() - axis;
    const bool top = n.z() >= kTopFacingMinCos;
    const bool interior = inner_rim > tolerance_m && radial.norm() <= inner_rim + tolerance_m &&
                          n.head<2>().dot(radial) < 0.0;
    s.exempt[i] = top || interior;
  }
}

std::unique_ptr<ObjectShape> make_shape(const WorldObject& o, bool with_exemption,
                                        double tolerance_m) {
  auto s = std::make_unique<ObjectShape>();
  const TriangleMesh& m = o.shape.mesh;
  s->vertices = m.vertices;
  for (const Eigen::Vector3i& t : m.triangles) {
    s->triangles.push_back({m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]});
    s->all.emplace_back(to_point(m.vertices[t[0]]), to_point(m.vertices[t[1]]),
                        to_point(m.vertices[t[2]]));
  }
  s->box = m.bounds();
  s->exempt.assign(s->triangles.size(), 0);
  if (with_exemption) mark_exempt(*s, tolerance_m);
  s->counted_vertex.assign(s->vertices.size(), 0);
  for (std::size_t i = 0; i < s->triangles.size(); ++i) {
    if (s->exempt[i]) {
      s->has_exempt = true;
      continue;
    }
    s->counted.push_back(s->all[i]);
    for (int k = 0; k < 3; ++k) s->counted_vertex[static_cast<std::size_t>(m.triangles[i][k])] = 1;
  }
  s->tree.insert(s->all.begin(), s->all.end());
  s->tree.build();
  s->tree.accelerate_distance_queries();
  if (s->has_exempt) {
    s->counted_tree.insert(s->counted.begin(), s->counted.end());
    s->counted_tree.build();
  }
  // The inside test needs a closed triangle mesh (the library's meshes are; a face that does not
  // fit a manifold leaves the object with surface tests only).
  std::vector<Mesh::Vertex_index> v;
  for (const Eigen::Vector3d& p : m.vertices) v.push_back(s->mesh.add_vertex(to_point(p)));
  bool ok = true;
  for (const Eigen::Vector3i& t : m.triangles)
    ok = ok && s->mesh.add_face(v[t[0]], v[t[1]], v[t[2]]) != Mesh::null_face();
  if (ok && CGAL::is_closed(s->mesh)) s->side = std::make_unique<Side>(s->mesh);
  return s;
}

const Tree& counted_tree(const ObjectShape& s, bool final_stage) {
  return final_stage && s.has_exempt ? s.counted_tree : s.tree;
}

// A hand box shrunk by t on every side: centre and half extents (TCP frame).
struct ErodedBox {
  Eigen::Vector3d centre_tcp, half_m;
  ErodedBox(const HandBox& b, double t)
      : centre_tcp((b.lo_grasp + b.hi_grasp) / 2.0),
        half_m(((b.hi_grasp - b.lo_grasp) / 2.0).array().max(t + 1e-6) - t) {}
  std::array<Eigen::Vector3d, 8> corners(const Pose& frame_from_tcp) const {
    std::array<Eigen::Vector3d, 8> c;
    for (int i = 0; i < 8; ++i)
      c[static_cast<std::size_t>(i)] =
          frame_from_tcp * (centre_tcp + Eigen::Vector3d((i & 1) ? half_m.x() : -half_m.x(),
                                                         (i & 2) ? half_m.y() : -half_m.y(),
                                                         (i & 4) ? half_m.z() : -half_m.z()));
    return c;
  }
};

// Eroded box against object shape s placed at object_from_tcp.
bool box_contact(const ObjectShape& s, const ErodedBox& b, const Pose& object_from_tcp,
                 bool final_stage) {
  const std::array<Eigen::Vector3d, 8> c = b.corners(object_from_tcp);
  Eigen::AlignedBox3d aabb;
  for (const Eigen::Vector3d& p : c) aabb.extend(p);
  if (!aabb.intersects(s.box)) return false;
  const bool exempting = final_stage && s.has_exempt;
  const Tree& tree = counted_tree(s, final_stage);
  static constexpr int kFaces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  if (!(exempting && s.counted.empty()))
    for (const auto& q : kFaces) {
      const auto p = [&](int k) { return to_point(c[static_cast<std::size_t>(q[k])]); };
      if (tree.do_intersect(Triangle(p(0), p(1), p(2))) ||
          tree.do_intersect(Triangle(p(0), p(2), p(3))))
        return true;
    }
  const Pose tcp_from_object = object_from_tcp.inverse();
  for (std::size_t i = 0; i < s.vertices.size(); ++i) {
    if (!s.counted_vertex[i] || !aabb.contains(s.vertices[i])) continue;
    const Eigen::Vector3d local = tcp_from_object * s.vertices[i] - b.centre_tcp;
    if ((local.cwiseAbs().array() <= b.half_m.array()).all()) return true;
  }
  return s.deep(object_from_tcp * b.centre_tcp, 0.0, exempting);
}

// Held shape a (at b_from_a) against shape b.
bool held_contact(const ObjectShape& a, const ObjectShape& b, const Pose& b_from_a, double t,
                  bool final_stage) {
  Eigen::AlignedBox3d a_in_b;
  for (int i = 0; i < 8; ++i)
    a_in_b.extend(b_from_a * a.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  if (!a_in_b.intersects(b.box)) return false;
  const bool exempting = final_stage && b.has_exempt;
  std::vector<std::array<Eigen::Vector3d, 3>> moved;  // a's triangles near b, in b's frame
  bool crossing = false;
  for (const auto& tri : a.triangles) {
    const std::array<Eigen::Vector3d, 3> m{b_from_a * tri[0], b_from_a * tri[1], b_from_a * tri[2]};
    if (!box_of(m).intersects(b.box)) continue;
    moved.push_back(m);
    crossing =
        crossing || b.tree.do_intersect(Triangle(to_point(m[0]), to_point(m[1]), to_point(m[2])));
  }
  const Pose a_from_b = b_from_a.inverse();
  if (!crossing) {  // disjoint surfaces: either solid inside the other, or apart
    if (!a.vertices.empty() && b.deep(b_from_a * a.vertices.front(), 0.0, exempting)) return true;
    for (std::size_t i = 0; i < b.vertices.size(); ++i)
      if (b.counted_vertex[i] || !exempting) return a.inside(a_from_b * b.vertices[i]);
    return false;
  }
  const Eigen::AlignedBox3d region = a_in_b.intersection(b.box);
  for (const auto& m : moved) {
    if (!box_of(m).intersects(region)) continue;
    if (any_sample(m, kDepthSampleSpacing_m,
                   [&](const Eigen::Vector3d& p) { return b.deep(p, t, exempting); }))
      return true;
  }
  for (std::size_t i = 0; i < b.triangles.size(); ++i) {
    if (exempting && b.exempt[i]) continue;
    if (!box_of(b.triangles[i]).intersects(region)) continue;
    if (any_sample(b.triangles[i], kDepthSampleSpacing_m,
                   [&](const Eigen::Vector3d& q) { return a.deep(a_from_b * q, t, false); }))
      return true;
  }
  return false;
}

// The inner face of a finger closed on the held shape: where a ray from the open finger's pad
// centre along the closing line first meets the object (0 when it misses).
double finger_on_object(const ObjectShape& held, const Pose& held_from_tcp, double travel_m,
                        double side) {
  const Eigen::Vector3d from = held_from_tcp * Eigen::Vector3d(0.0, side * travel_m, 0.0);
  const Eigen::Vector3d dir = held_from_tcp.linear() * Eigen::Vector3d(0.0, -side, 0.0);
  const auto hit = held.tree.first_intersection(
      Ray(to_point(from), Kernel::Vector_3(dir.x(), dir.y(), dir.z())));
  if (!hit) return 0.0;
  const Point* p = boost::get<Point>(&hit->first);
  if (p == nullptr) return 0.0;
  return std::clamp(travel_m - (to_eigen(*p) - from).norm(), 0.0, travel_m);
}

}  // namespace

CollisionChecker::CollisionChecker(const std::vector<WorldObject>& objects,
                                   const CollisionRule& rule, double tolerance_m,
                                   const FrankaHandModel& hand)
    : impl_(std::make_unique<Impl>()), rule_(rule), tolerance_m_(tolerance_m), hand_(hand) {
  const bool exempting = rule.exemption == ContactExemption::kTargetTopAndInterior;
  for (std::size_t i = 0; i < objects.size(); ++i)
    impl_->shapes.push_back(
        make_shape(objects[i], exempting && static_cast<int>(i) == rule.target, tolerance_m));
}

CollisionChecker::~CollisionChecker() = default;

bool CollisionChecker::final_stage(const std::vector<WorldObject>& objects, int held) const {
  if (rule_.exemption != ContactExemption::kTargetTopAndInterior || held < 0 ||
      held != rule_.actor || rule_.target < 0)
    return false;
  const WorldObject& target = objects[static_cast<std::size_t>(rule_.target)];
  const Eigen::Vector3d lowest =
      object_geometry(objects[static_cast<std::size_t>(held)]).lowest_world;
  const Eigen::Vector3d p = target.world_from_object.inverse() * lowest;
  return std::abs(p.x()) <= target.shape.size_m.x() / 2.0 &&
         std::abs(p.y()) <= target.shape.size_m.y() / 2.0;
}

std::optional<Contact> CollisionChecker::first_contact(const std::vector<WorldObject>& objects,
                                                       const Pose& world_from_tcp, bool hand_closed,
                                                       int held) const {
  const double t = tolerance_m_;
  const double travel = hand_.max_opening_m / 2.0;
  double left = travel, right = travel;
  if (hand_closed) {
    left = right = 0.0;
    if (held >= 0) {
      const Pose held_from_tcp =
          objects[static_cast<std::size_t>(held)].world_from_object.inverse() * world_from_tcp;
      left = finger_on_object(*impl_->shapes[static_cast<std::size_t>(held)], held_from_tcp, travel,
                              1.0);
      right = finger_on_object(*impl_->shapes[static_cast<std::size_t>(held)], held_from_tcp,
                               travel, -1.0);
    }
  }
  std::vector<ErodedBox> boxes;
  for (const HandBox& b : franka_hand_boxes(hand_, left, right)) boxes.emplace_back(b, t);
  // The table.
  for (std::size_t k = 0; k < boxes.size(); ++k)
    for (const Eigen::Vector3d& c : boxes[k].corners(world_from_tcp))
      if (c.z() < 0.0) return Contact{kHandPartNames[k], "table"};
  if (held >= 0) {
    const Pose& world_from_held = objects[static_cast<std::size_t>(held)].world_from_object;
    for (const Eigen::Vector3d& v : impl_->shapes[static_cast<std::size_t>(held)]->vertices)
      if ((world_from_held * v).z() < -t) return Contact{"held", "table"};
  }
  const bool final = final_stage(objects, held);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (static_cast<int>(i) == held) continue;  // the grasped object and the fingers on it
    if (rule_.exemption == ContactExemption::kTarget && held >= 0 && held == rule_.actor &&
        static_cast<int>(i) == rule_.target)
      continue;  // the part's mount (a drawer front on its cabinet)
    const ObjectShape& s = *impl_->shapes[i];
    const bool exempting = final && static_cast<int>(i) == rule_.target;
    const Pose object_from_tcp = objects[i].world_from_object.inverse() * world_from_tcp;
    for (std::size_t k = 0; k < boxes.size(); ++k)
      if (box_contact(s, boxes[k], object_from_tcp, exempting))
        return Contact{kHandPartNames[k], objects[i].name};
    if (held >= 0) {
      const Pose b_from_a = objects[i].world_from_object.inverse() *
                            objects[static_cast<std::size_t>(held)].world_from_object;
      if (held_contact(*impl_->shapes[static_cast<std::size_t>(held)], s, b_from_a, t, exempting))
        return Contact{"held", objects[i].name};
    }
  }
  return std::nullopt;
}

}  // namespace tasc
