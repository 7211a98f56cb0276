#include "tasc/synth/object_library.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"

namespace tasc {

// ---- TriangleMesh ------------------------------------------------------------------------------

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const Eigen::Vector3i& t : other.triangles)
    triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

TriangleMesh TriangleMesh::transformed(const Pose& b_from_a) const {
  TriangleMesh out = *this;
  for (Eigen::Vector3d& v : out.vertices) v = b_from_a * v;
  return out;
}

Eigen::AlignedBox3d TriangleMesh::bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : vertices) box.extend(v);
  return box;
}

double TriangleMesh::surface_area_m2() const {
  double area = 0.0;
  for (const Eigen::Vector3i& t : triangles)
    area += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return area;
}

double TriangleMesh::signed_volume_m3() const {
  double volume = 0.0;
  for (const Eigen::Vector3i& t : triangles)
    volume += vertices[t[0]].dot(vertices[t[1]].cross(vertices[t[2]])) / 6.0;
  return volume;
}

double cavity_floor_z(const Cavity& cavity, double rho_m) {
  const std::vector<Eigen::Vector2d>& p = cavity.profile_rz;
  if (rho_m >= p.back().x()) return p.back().y();
  double h = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const Eigen::Vector2d &a = p[i], &b = p[i + 1];
    if (rho_m < a.x() || rho_m > b.x()) continue;
    h = std::max(h, b.x() - a.x() < 1e-12
                        ? std::max(a.y(), b.y())
                        : a.y() + (b.y() - a.y()) * (rho_m - a.x()) / (b.x() - a.x()));
  }
  return h;
}

std::vector<Pose> sample_grasp_frames(const GraspRegion& region, int count) {
  std::vector<Pose> frames;
  const Eigen::Vector3d z = region.approach_object.normalized();
  const Eigen::Vector3d y = (region.closing_object - region.closing_object.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = y.cross(z);
  R.col(1) = y;
  R.col(2) = z;
  const int n = std::max(1, count);
  for (int i = 0; i < n; ++i) {
    const double s = n == 1 ? 0.5 : static_cast<double>(i) / (n - 1);
    frames.push_back(make_pose(R, region.p0_object + s * (region.p1_object - region.p0_object)));
  }
  return frames;
}

namespace {

// ---- Mesh builders (all produce closed meshes, oriented outward by orient_outward) ----------

void orient_outward(TriangleMesh& mesh) {
  if (mesh.signed_volume_m3() < 0.0)
    for (Eigen::Vector3i& t : mesh.triangles) std::swap(t[1], t[2]);
}

// Solid of revolution about the z axis. `profile` holds (r, z) points from a point on the axis
// (r = 0) to another point on the axis, every point in between with r > 0. `segments` must be a
// multiple of 4 so that the bounding box extents along x and y are both 2 r_max.
TriangleMesh revolve(const std::vector<Eigen::Vector2d>& profile, int segments) {
  TriangleMesh m;
  std::vector<std::vector<int>> rings;
  for (const Eigen::Vector2d& p : profile) {
    std::vector<int> ring;
    if (p.x() <= 0.0) {
      ring.push_back(static_cast<int>(m.vertices.size()));
      m.vertices.emplace_back(0.0, 0.0, p.y());
    } else {
      for (int j = 0; j < segments; ++j) {
        const double a = 2.0 * kPi * j / segments;
        ring.push_back(static_cast<int>(m.vertices.size()));
        m.vertices.emplace_back(p.x() * std::cos(a), p.x() * std::sin(a), p.y());
      }
    }
    rings.push_back(ring);
  }
  for (std::size_t i = 0; i + 1 < rings.size(); ++i) {
    const auto& lo = rings[i];
    const auto& hi = rings[i + 1];
    for (int j = 0; j < segments; ++j) {
      const int jn = (j + 1) % segments;
      const bool lo_pole = lo.size() == 1, hi_pole = hi.size() == 1;
      const int a = lo[lo_pole ? 0 : j], b = lo[lo_pole ? 0 : jn];
      const int c = hi[hi_pole ? 0 : j], d = hi[hi_pole ? 0 : jn];
      if (!lo_pole) m.triangles.emplace_back(a, b, c);
      if (!hi_pole) m.triangles.emplace_back(c, b, d);
    }
  }
  orient_outward(m);
  return m;
}

TriangleMesh box_mesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(centre + 0.5 * Eigen::Vector3d((i & 1) ? size.x() : -size.x(),
                                                        (i & 2) ? size.y() : -size.y(),
                                                        (i & 4) ? size.z() : -size.z()));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  orient_outward(m);
  return m;
}

// A tube of circular cross-section swept along a planar centreline (plane normal `binormal`),
// radius radii[i] at centreline[i], closed with flat caps at both ends.
TriangleMesh sweep_tube(const std::vector<Eigen::Vector3d>& centreline,
                        const std::vector<double>& radii, const Eigen::Vector3d& binormal,
                        int segments) {
  TriangleMesh m;
  const int n = static_cast<int>(centreline.size());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d tangent =
        (centreline[std::min(i + 1, n - 1)] - centreline[std::max(i - 1, 0)]).normalized();
    const Eigen::Vector3d normal = binormal.cross(tangent).normalized();
    for (int j = 0; j < segments; ++j) {
      const double a = 2.0 * kPi * j / segments;
      m.vertices.push_back(centreline[i] +
                           radii[i] * (std::cos(a) * normal + std::sin(a) * binormal));
    }
  }
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j < segments; ++j) {
      const int jn = (j + 1) % segments;
      const int a = i * segments + j, b = i * segments + jn, c = (i + 1) * segments + j,
                d = (i + 1) * segments + jn;
      m.triangles.emplace_back(a, c, b);
      m.triangles.emplace_back(b, c, d);
    }
  const int first_cap = static_cast<int>(m.vertices.size());
  m.vertices.push_back(centreline.front());
  m.vertices.push_back(centreline.back());
  for (int j = 0; j < segments; ++j) {
    const int jn = (j + 1) % segments;
    m.triangles.emplace_back(first_cap, j, jn);
    m.triangles.emplace_back(first_cap + 1, (n - 1) * segments + jn, (n - 1) * segments + j);
  }
  orient_outward(m);
  return m;
}

// Maps the z axis onto the x axis (rotation of +90 degrees about y): for objects built as solids
// of revolution about z that lie on the table along their axis 0.
Pose z_to_x() {
  return make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitY())),
                   Eigen::Vector3d::Zero());
}

// ---- Categories ---------------------------------------------------------------------------

struct Builder {
  ObjectInstance obj;
  std::function<double(const std::string&, double)> vary;  // (name, nominal) -> value
  double param(const std::string& name, double nominal) {
    const double v = vary(name, nominal);
    obj.shape_params[name] = v;
    return v;
  }
  void grasp(const std::string& name, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
             const Eigen::Vector3d& approach, const Eigen::Vector3d& closing, double width,
             bool symmetric = false) {
    obj.grasps.push_back(
        {name, p0, p1, approach.normalized(), closing.normalized(), width, symmetric});
  }
};

const Eigen::Vector3d kX = Eigen::Vector3d::UnitX(), kY = Eigen::Vector3d::UnitY(),
                      kZ = Eigen::Vector3d::UnitZ();
const Eigen::Vector3d kDown = -Eigen::Vector3d::UnitZ();

void build_plate(Builder& b) {
  const double R = b.param("radius", 0.125), h = b.param("height", 0.022),
               w = b.param("rim_width", 0.035);
  b.obj.mesh = revolve({{0, 0},
                        {0.6 * R, 0},
                        {R, 0.7 * h},
                        {R, h},
                        {R - w, h},
                        {R - w - 0.01, 0.3 * h},
                        {0, 0.3 * h}},
                       48);
  b.obj.cavity = Cavity{{0, 0}, {{0, 0.3 * h}, {R - w - 0.01, 0.3 * h}, {R - w, h}}};
  // Edge pinch: the hand comes in horizontally toward the centre, jaws close vertically.
  const Eigen::Vector3d c(R - 0.012, 0, 0.8 * h);
  b.grasp("rim", c, c, -kX, kZ, 0.45 * h, true);
}

void build_peg_block(Builder& b) {
  const double L = b.param("length", 0.12), W = b.param("width", 0.06), H = b.param("height", 0.04),
               r = b.param("peg_radius", 0.011), hp = b.param("peg_height", 0.045);
  b.obj.mesh = box_mesh({0, 0, H / 2}, {L, W, H});
  b.obj.mesh.append(revolve({{0, H - 0.002}, {r, H - 0.002}, {r, H + hp}, {0, H + hp}}, 32));
  b.grasp("block", {-L / 2 + 0.015, 0, H - 0.015}, {-r - 0.025, 0, H - 0.015}, kDown, kY, W);
  b.grasp("peg", {0, 0, H + hp - 0.012}, {0, 0, H + hp - 0.012}, kDown, kY, 2 * r);
}

void build_banana(Builder& b) {
  const double L = b.param("chord_length", 0.19), s = b.param("bend", 0.035),
               r = b.param("radius", 0.0185);
  // Arc in the table plane through (+-L/2, 0) bulging toward +y by s.
  const double Rc = (L * L / 4.0 + s * s) / (2.0 * s), phi = std::asin(L / 2.0 / Rc);
  std::vector<Eigen::Vector3d> line;
  std::vector<double> radii;
  const int n = 41;
  for (int i = 0; i < n; ++i) {
    const double t = -1.0 + 2.0 * i / (n - 1), a = t * phi;
    line.emplace_back(Rc * std::sin(a), Rc * std::cos(a) - (Rc - s), r);
    radii.push_back(r * (0.3 + 0.7 * std::sqrt(std::max(0.0, 1.0 - t * t))));
  }
  b.obj.mesh = sweep_tube(line, radii, kZ, 24);
  b.grasp("middle", {-0.03, s - 0.002, r}, {0.03, s - 0.002, r}, kDown, kY, 2 * r);
}

void build_hammer(Builder& b) {
  const double L = b.param("length", 0.30), r = b.param("handle_radius", 0.014),
               hy = b.param("head_length", 0.11), hx = b.param("head_width", 0.032),
               hz = std::max(b.param("head_height", 0.032), 2 * r + 0.002);
  b.obj.shape_params["head_height"] = hz;
  b.obj.mesh =
      revolve({{0, 0}, {r, 0}, {r, L - hx / 2}, {0, L - hx / 2}}, 32).transformed(z_to_x());
  b.obj.mesh.append(box_mesh({L - hx / 2, 0, 0}, {hx, hy, hz}));
  b.grasp("handle", {0.03, 0, 0}, {L - hx - 0.05, 0, 0}, kDown, kY, 2 * r);
}

void build_mug(Builder& b) {
  const double R = b.param("radius", 0.037), H = b.param("height", 0.095),
               t = b.param("wall", 0.005), Rh = b.param("handle_radius", 0.028),
               rh = b.param("handle_thickness", 0.005);
  b.obj.mesh = revolve({{0, 0}, {R, 0}, {R, H}, {R - t, H}, {R - t, 0.008}, {0, 0.008}}, 48);
  b.obj.cavity = Cavity{{0, 0}, {{0, 0.008}, {R - t, 0.008}, {R - t, H}}};
  std::vector<Eigen::Vector3d> line;
  std::vector<double> radii;
  for (int i = 0; i <= 24; ++i) {
    const double a = -kPi / 2 + kPi * i / 24.0;
    line.emplace_back(R - 0.002 + Rh * std::cos(a), 0, H / 2 + Rh * std::sin(a));
    radii.push_back(rh);
  }
  b.obj.mesh.append(sweep_tube(line, radii, -kY, 16));
  // Rim pinch opposite the handle; body grasp from the side opposite the handle.
  b.grasp("rim", {-R + t / 2, 0, H - 0.012}, {-R + t / 2, 0, H - 0.012}, kDown, kX, t);
  b.grasp("body", {0, 0, 0.3 * H}, {0, 0, 0.7 * H}, kX, kY, 2 * R);
}

void build_marker(Builder& b) {
  const double L = b.param("length", 0.135), r = b.param("radius", 0.009);
  // Built along z from the tip (z = 0) to the cap, then laid along x: axis 0 points tip -> cap.
  b.obj.mesh = revolve({{0, 0}, {0.003, 0}, {r, 0.016}, {r, L}, {0, L}}, 32).transformed(z_to_x());
  b.grasp("body", {0.035, 0, 0}, {L - 0.02, 0, 0}, kDown, kY, 2 * r);
}

void build_box(Builder& b) {
  const double L = b.param("length", 0.12), W = b.param("width", 0.065),
               H = b.param("height", 0.05);
  b.obj.mesh = box_mesh({0, 0, H / 2}, {L, W, H});
  b.grasp("top", {-L / 2 + 0.02, 0, H - 0.015}, {L / 2 - 0.02, 0, H - 0.015}, kDown, kY, W);
}

void build_can(Builder& b) {
  const double R = b.param("radius", 0.033), H = b.param("height", 0.122);
  b.obj.mesh = revolve({{0, 0}, {R, 0}, {R, H}, {0, H}}, 48);
  b.grasp("body", {0, 0, 0.3 * H}, {0, 0, 0.7 * H}, kX, kY, 2 * R, true);
}

void build_bottle(Builder& b) {
  const double R = b.param("radius", 0.034), H = b.param("height", 0.22),
               rn = b.param("neck_radius", 0.013);
  const double shoulder = 0.62 * H, neck = 0.78 * H;
  b.obj.mesh = revolve({{0, 0}, {R, 0}, {R, shoulder}, {rn, neck}, {rn, H}, {0, H}}, 48);
  b.grasp("body", {0, 0, 0.25 * H}, {0, 0, 0.5 * H}, kX, kY, 2 * R, true);
  b.grasp("neck", {0, 0, neck + 0.01}, {0, 0, H - 0.01}, kX, kY, 2 * rn, true);
}

void build_bowl(Builder& b) {
  const double R = b.param("radius", 0.08), H = b.param("height", 0.06), t = b.param("wall", 0.006);
  std::vector<Eigen::Vector2d> outer, profile{{0, 0}};
  for (int k = 0; k <= 6; ++k)
    outer.emplace_back(R * (0.45 + 0.55 * std::sin(kPi / 2 * k / 6.0)), H * k / 6.0);
  profile.insert(profile.end(), outer.begin(), outer.end());
  for (int k = 6; k >= 0; --k) profile.emplace_back(outer[k].x() - t, std::max(outer[k].y(), t));
  profile.emplace_back(0, t);
  b.obj.mesh = revolve(profile, 48);
  Cavity cavity;  // the inner surface, from the floor centre to the rim
  for (auto it = profile.rbegin(); it != profile.rend() && it->y() < H; ++it)
    cavity.profile_rz.push_back(*it);
  cavity.profile_rz.emplace_back(outer[6].x() - t, H);
  b.obj.cavity = cavity;
  b.grasp("rim", {R - t / 2, 0, H - 0.012}, {R - t / 2, 0, H - 0.012}, kDown, kX, t, true);
}

void build_cup(Builder& b) {
  const double Rb = b.param("bottom_radius", 0.028), Rt = b.param("top_radius", 0.037),
               H = b.param("height", 0.09), t = 0.003;
  b.obj.mesh = revolve({{0, 0}, {Rb, 0}, {Rt, H}, {Rt - t, H}, {Rb - t, 0.004}, {0, 0.004}}, 48);
  b.obj.cavity = Cavity{{0, 0}, {{0, 0.004}, {Rb - t, 0.004}, {Rt - t, H}}};
  b.grasp("body", {0, 0, 0.5 * H}, {0, 0, 0.5 * H}, kX, kY, Rb + Rt, true);
}

void build_scale(Builder& b) {
  const double L = b.param("length", 0.19), W = b.param("width", 0.15),
               H = b.param("height", 0.022), rp = b.param("platform_radius", 0.065);
  b.obj.mesh = box_mesh({0, 0, H / 2}, {L, W, H});
  b.obj.mesh.append(
      revolve({{0, H - 0.001}, {rp, H - 0.001}, {rp, H + 0.006}, {0, H + 0.006}}, 48));
  b.grasp("edge", {L / 2 - 0.015, -W / 4, H / 2}, {L / 2 - 0.015, W / 4, H / 2}, -kX, kZ, H);
}

void build_tube(Builder& b) {
  const double L = b.param("length", 0.15), r = b.param("radius", 0.008);
  // Round bottom at z = 0, flat cap at z = L; laid along x: axis 0 points bottom -> cap.
  std::vector<Eigen::Vector2d> profile{{0, 0}};
  for (int k = 1; k <= 6; ++k) {
    const double a = kPi / 2 * k / 6.0;
    profile.emplace_back(r * std::sin(a), r - r * std::cos(a));
  }
  profile.emplace_back(r, L);
  profile.emplace_back(0, L);
  b.obj.mesh = revolve(profile, 32).transformed(z_to_x());
  b.grasp("body", {0.04, 0, 0}, {L - 0.02, 0, 0}, kDown, kY, 2 * r);
}

void build_orange(Builder& b) {
  // A slightly flattened sphere (an oblate spheroid), resting on its flat-ish bottom.
  const double R = b.param("radius", 0.035), H = b.param("height", 0.064);
  std::vector<Eigen::Vector2d> profile;
  for (int k = 0; k <= 12; ++k) {
    const double a = -kPi / 2 + kPi * k / 12.0;
    profile.emplace_back(R * std::cos(a), H / 2 + H / 2 * std::sin(a));
  }
  profile.front().x() = profile.back().x() = 0.0;
  b.obj.mesh = revolve(profile, 32);
  b.grasp("body", {0, 0, H / 2}, {0, 0, H / 2}, kDown, kY, 2 * R, true);
}

// The cabinet's body: a closed box, its front face at -y (axis 1 points from the front inward).
void build_cabinet(Builder& b) {
  const double L = b.param("length", 0.34), D = b.param("depth", 0.26), H = b.param("height", 0.24);
  b.obj.mesh = box_mesh({0, 0, H / 2}, {L, D, H});
}

// The cabinet's hinged drawer front: a panel (axis 0 along its width, outer face at -y) with a
// bar handle standing off the centre of the outer face, hinged along its inner edge at
// x = -width / 2. Axis -z turns the free end outward (away from the cabinet) for positive angles.
void build_drawer(Builder& b) {
  const double W = b.param("width", 0.30), T = b.param("thickness", 0.018),
               H = b.param("height", 0.20), rb = b.param("handle_radius", 0.006),
               so = b.param("handle_standoff", 0.035), lh = b.param("handle_length", 0.10);
  b.obj.mesh = box_mesh({0, 0, H / 2}, {W, T, H});
  const double zh = 0.5 * H, xc = 0.0,
               yb = -T / 2 - so;  // centred: the panel's axes stay principal
  // Bar along axis 0 and two square posts to the panel.
  b.obj.mesh.append(revolve({{0, 0}, {rb, 0}, {rb, lh}, {0, lh}}, 16)
                        .transformed(make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(kPi / 2.0, kY)),
                                               Eigen::Vector3d(xc - lh / 2, yb, zh))));
  for (const double xp : {xc - lh / 2 + rb, xc + lh / 2 - rb})
    b.obj.mesh.append(box_mesh({xp, -T / 2 - so / 2, zh}, {2 * rb, so, 2 * rb}));
  // From above, the jaws closing across the bar (the finger between bar and panel fits the gap).
  b.grasp("handle", {xc - 0.025, yb, zh}, {xc + 0.025, yb, zh}, kDown, kY, 2 * rb);
  b.obj.hinge = Hinge{{-W / 2, T / 2, H / 2}, -kZ, 0.0, 1.75};
}

struct CategorySpec {
  const char* name;
  const char* role;
  std::array<std::uint8_t, 3> colour;
  void (*build)(Builder&);
};

const CategorySpec kCategories[] = {
    {"plate", "target", {236, 234, 226}, &build_plate},
    {"peg_block", "target", {150, 96, 52}, &build_peg_block},
    {"banana", "actor", {232, 198, 42}, &build_banana},
    {"hammer", "actor", {88, 90, 100}, &build_hammer},
    {"mug", "both", {196, 40, 42}, &build_mug},
    {"marker", "actor", {32, 82, 200}, &build_marker},
    {"box", "distractor", {62, 150, 72}, &build_box},
    {"can", "distractor", {222, 96, 30}, &build_can},
    {"bottle", "distractor", {40, 150, 160}, &build_bottle},
    {"bowl", "distractor", {140, 180, 232}, &build_bowl},
    {"cup", "distractor", {230, 130, 172}, &build_cup},
    {"scale", "distractor", {44, 44, 50}, &build_scale},
    {"tube", "distractor", {170, 60, 170}, &build_tube},
    // Not drawn by --n-objects (drawn_object_categories): the real-robot tasks' objects.
    {"orange", "actor", {240, 140, 20}, &build_orange},
    {"cabinet", "target", {200, 190, 170}, &build_cabinet},
    {"drawer", "actor", {120, 84, 60}, &build_drawer},
};
constexpr std::size_t kDrawnCategories = 13;

const CategorySpec& spec_of(const std::string& category) {
  for (const CategorySpec& s : kCategories)
    if (category == s.name) return s;
  std::string known;
  for (const CategorySpec& s : kCategories)
    known += std::string(known.empty() ? "" : ", ") + s.name;
  throw InputError("object library", "category",
                   "unknown category '" + category + "' (known: " + known + ")");
}

ObjectInstance build(const std::string& category,
                     const std::function<double(const std::string&, double)>& vary) {
  const CategorySpec& spec = spec_of(category);
  Builder b;
  b.vary = vary;
  b.obj.category = spec.name;
  b.obj.role = spec.role;
  b.obj.colour_rgb = spec.colour;
  spec.build(b);
  // Move the origin to the bounding-box centre (the object frame's definition).
  const Eigen::AlignedBox3d box = b.obj.mesh.bounds();
  const Eigen::Vector3d centre = box.center();
  for (Eigen::Vector3d& v : b.obj.mesh.vertices) v -= centre;
  for (GraspRegion& g : b.obj.grasps) {
    g.p0_object -= centre;
    g.p1_object -= centre;
  }
  if (b.obj.hinge) b.obj.hinge->point_object -= centre;
  if (b.obj.cavity) {
    b.obj.cavity->axis_object -= centre.head<2>();
    for (Eigen::Vector2d& p : b.obj.cavity->profile_rz) p.y() -= centre.z();
  }
  b.obj.size_m = box.sizes();
  return b.obj;
}

}  // namespace

const std::vector<std::string>& object_categories() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const CategorySpec& s : kCategories) v.emplace_back(s.name);
    return v;
  }();
  return names;
}

const std::vector<std::string>& drawn_object_categories() {
  static const std::vector<std::string> names(object_categories().begin(),
                                              object_categories().begin() + kDrawnCategories);
  return names;
}

std::string mounted_on(const std::string& category) {
  return category == "drawer" ? "cabinet" : "";
}

std::optional<Pose> mount_pose(const ObjectInstance& body, const ObjectInstance& part) {
  if (mounted_on(part.category) != body.category || body.category.empty()) return std::nullopt;
  // The part's inner face (its +y extreme) on the body's front face (y = -depth / 2), centred
  // across the face, top edges flush.
  const Eigen::AlignedBox3d bb = body.mesh.bounds(), pb = part.mesh.bounds();
  const Eigen::Vector3d t(0.0, bb.min().y() - pb.max().y(), bb.max().z() - pb.max().z());
  return make_pose(Eigen::Matrix3d::Identity(), t);
}

bool is_object_category(const std::string& category) {
  const auto& c = object_categories();
  return std::find(c.begin(), c.end(), category) != c.end();
}

ObjectInstance make_object(const std::string& category, Rng& rng) {
  return build(category, [&rng](const std::string&, double nominal) {
    return nominal * rng.uniform(0.92, 1.08);
  });
}

ObjectInstance make_nominal_object(const std::string& category) {
  return build(category, [](const std::string&, double nominal) { return nominal; });
}

ObjectInstance make_object_from_params(const std::string& category,
                                       const std::map<std::string, double>& shape_params,
                                       const std::string& source) {
  return build(category, [&](const std::string& name, double) {
    const auto it = shape_params.find(name);
    if (it == shape_params.end())
      throw InputError(source, "shape_params." + name,
                       "missing (needed to rebuild the " + category + ")");
    if (!std::isfinite(it->second) || it->second <= 0.0)
      throw InputError(source, "shape_params." + name,
                       "must be a positive finite length in metres");
    return it->second;
  });
}

}  // namespace tasc
