#pragma once
// The synthetic object library: parametric triangle meshes built by our code, one per category,
// with canonical axes, graspable regions, a nominal task role and a colour (docs/synth.md).
//
// Object frame (TASC convention): origin at the centre of the mesh's axis-aligned bounding box in
// that frame, axis 2 up (the object rests on the table with axis 2 = world z), axis 0 the longest
// in-plane direction, axis 1 = axis 2 x axis 0 (right-handed). Units: metres.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/robot/franka_hand.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise seen from outside

  void append(const TriangleMesh& other);
  TriangleMesh transformed(const Pose& b_from_a) const;  // vertices mapped from frame a to b
  Eigen::AlignedBox3d bounds() const;
  double surface_area_m2() const;
  // Signed volume (divergence theorem); positive for a closed, outward-oriented mesh.
  double signed_volume_m3() const;
};

// A family of equivalent parallel-jaw grasps in the object frame. The grasp centre (midpoint
// between the fingertips) may lie anywhere on the segment p0_object..p1_object; the hand moves
// along `approach_object` (unit, the direction of motion toward the object) and its jaws close
// along `closing_object` (unit, orthogonal to the approach); the object is `width_m` thick between
// the jaws there (< kFrankaHandMaxOpening_m). When `symmetric_about_axis2` is set, the object is a
// solid of revolution about its axis 2 and every rotation of the region about that axis (through
// the origin) is an equally valid grasp.
struct GraspRegion {
  std::string name;
  Eigen::Vector3d p0_object = Eigen::Vector3d::Zero();
  Eigen::Vector3d p1_object = Eigen::Vector3d::Zero();
  Eigen::Vector3d approach_object = -Eigen::Vector3d::UnitZ();
  Eigen::Vector3d closing_object = Eigen::Vector3d::UnitY();
  double width_m = 0.0;
  bool symmetric_about_axis2 = false;
};

// `count` grasp frames object_from_grasp evenly along the region's segment (count >= 1; one
// frame at the midpoint when count == 1). Grasp frame: Franka Hand convention, z = approach,
// y = closing direction, x = y cross z, origin at the grasp centre.
std::vector<Pose> sample_grasp_frames(const GraspRegion& region, int count);

// The open inside of a hollow object (mug, cup, bowl, plate), a solid of revolution about a
// vertical axis through `axis_object` (x, y in the object frame): `profile_rz` = (r, z) points of
// its inner surface in the object frame, from the floor centre (r = 0) outward and upward to the
// rim (the last point: radius of the opening, height of the rim top). r never decreases along the
// profile; equal r = a vertical wall. What rests inside it (tasc synth's nested objects) stays
// above this surface (cavity_floor_z).
struct Cavity {
  Eigen::Vector2d axis_object = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> profile_rz;
};
// Height (object frame) of the cavity's inner surface at distance rho_m from its axis: the
// highest profile point at that radius (a vertical wall counts at its top); beyond the opening,
// the rim height.
double cavity_floor_z(const Cavity& cavity, double rho_m);

struct ObjectInstance {
  std::string category;
  std::string role;                          // nominal task role: actor, target, both, distractor
  std::array<std::uint8_t, 3> colour_rgb{};  // category colour, sRGB
  TriangleMesh mesh;                         // in the object frame
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  // bounding-box extents along axes 0,1,2
  std::map<std::string, double> shape_params;        // parametric values, metres
  std::vector<GraspRegion> grasps;
  std::optional<Hinge> hinge;    // articulated parts (the drawer front) only
  std::optional<Cavity> cavity;  // hollow objects only
};

// The categories, in a fixed order: the paper's simulation set first (plate, peg_block, banana,
// hammer, mug, marker), then the distractors (box, can, bottle, bowl, cup, scale, tube), then the
// objects of the paper's real-robot tasks that the seeded `--n-objects` draw leaves out (orange,
// cabinet, drawer: a drawer front is only ever mounted on a cabinet).
const std::vector<std::string>& object_categories();
bool is_object_category(const std::string& category);
// The categories a seeded `--n-objects` scene draws from (the first 13: the datasets made before
// the real-robot objects existed stay what they were).
const std::vector<std::string>& drawn_object_categories();

// Where an articulated part sits on the object it is mounted on (the drawer front on the
// cabinet's front face, top edges flush, closed): body_from_part, or nothing when `part` is not
// mounted on `body`'s category.
std::optional<Pose> mount_pose(const ObjectInstance& body, const ObjectInstance& part);
// The category a part is mounted on ("cabinet" for "drawer"), "" for a free object.
std::string mounted_on(const std::string& category);

// Builds one instance of `category`. Sizes are realistic nominal values scaled per parameter by
// seeded factors (about +-8 %); `rng` supplies them (the same rng state gives the same object).
// Throws InputError("object library", "category", ...) for an unknown category.
ObjectInstance make_object(const std::string& category, Rng& rng);
// The nominal instance (no variation), for documentation and tests.
ObjectInstance make_nominal_object(const std::string& category);
// Rebuilds the instance a scene's ground truth describes (ObjectTruth::category, shape_params):
// the same mesh and grasp regions the generator rendered, e.g. for the replay world. Throws
// InputError(source, "shape_params.<name>", ...) for a missing or non-positive parameter.
ObjectInstance make_object_from_params(const std::string& category,
                                       const std::map<std::string, double>& shape_params,
                                       const std::string& source);

}  // namespace tasc
