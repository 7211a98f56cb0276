#pragma once
// Grasp candidates for the grasp phase of TASC (paper Sec. III-C): read them from a learned
// planner's export (GraspNet / AnyGrasp array layout) or sample them with a classical antipodal
// sampler sized for the Franka Hand; thin them by farthest point sampling, add the jaw-flipped
// twins, keep the ones the FR3 can reach, and pick the one needing the least rotation from the
// current end-effector orientation. docs/grasp.md has the formats, the hand model and numbers.
//
// Grasp frame (ours, the Franka Hand TCP convention, same as lib/tasc/synth GraspRegion):
//   origin = TCP, the point midway between the fingertip pads;
//   z = approach (the direction the hand moves toward the object), y = closing direction (the
//   line joining the two pads), x = y cross z. Units: metres, radians.
// GraspNet / AnyGrasp frame: x = approach, y = closing, z = x cross y. The readers convert:
//   x_ours = -z_gn, y_ours = y_gn, z_ours = x_gn, i.e. R_ours = R_gn *
//   graspnet_from_tasc_rotation(),
// and the origin is kept (the GraspNet translation is the grasp centre between the fingers; see
// GraspReadOptions::match_fingertip_depth for the alternative).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/franka_hand.hpp"
#include "tasc/robot/inverse_kinematics.hpp"

namespace tasc {

struct GraspCandidate {
  Pose world_from_grasp = Pose::Identity();  // grasp frame (above) in the world frame
  double width_m = 0.0;  // jaw opening at contact: distance between the two pad contacts
  double score = 0.0;    // planner score, or our antipodal quality in [0, 1]; higher = better
  std::string object;    // object id / label it belongs to ("" = unknown)
  // Where the object sits on the pads: the contacts are at TCP + contact_depth_m z +- width/2 y,
  // 0 = the pad centre, up to pad_length/2 = the fingertip end (grasps of thin objects lying on
  // the table: the TCP is lifted so that the fingertips clear it). 0 for imported grasps.
  double contact_depth_m = 0.0;
  bool flipped = false;  // the 180-degree jaw-flip twin of another candidate
};

// The Franka Hand as three boxes in the grasp frame (docs/grasp.md "Hand model"), plus the
// opening limit. Finger i (i = left/right, y sign s = -1/+1) is the box
//   x in [-pad_width/2, pad_width/2], y in s*[w/2 + clearance, w/2 + clearance + finger_thickness],
//   z in [tip_z - finger_length, tip_z],  tip_z = pad_length/2 (the TCP is at the pad centre);
// the palm is x in [-palm_depth/2, palm_depth/2], y in [-palm_width/2, palm_width/2],
//   z in [tip_z - finger_length - palm_height, tip_z - finger_length].
struct FrankaHandModel {
  double max_opening_m = kFrankaHandMaxOpening_m;
  double pad_length_m = 0.0175;       // finger pad extent along the approach (z)
  double pad_width_m = 0.0152;        // finger pad extent along x
  double finger_length_m = 0.054;     // fingertip to palm, along z
  double finger_thickness_m = 0.012;  // along y, outward from the pad surface
  double palm_width_m = 0.204;        // hand body along y
  double palm_depth_m = 0.064;        // hand body along x
  double palm_height_m = 0.06;        // hand body along z (only the part near the fingers)
  // Free space left on each side between the object and a pad before closing: the fingers are
  // placed at y = +-(w/2 + clearance) for the collision check, and w + 2 clearance must fit in
  // max_opening_m.
  double clearance_m = 0.004;
};

// One box of the hand model in the grasp frame: axis-aligned, [lo, hi] per axis.
struct HandBox {
  Eigen::Vector3d lo_grasp = Eigen::Vector3d::Zero();
  Eigen::Vector3d hi_grasp = Eigen::Vector3d::Zero();
};
// Left finger, right finger, palm (in that order) for a grasp of width width_m.
std::vector<HandBox> hand_boxes(const FrankaHandModel& hand, double width_m);

// The support (table) plane in the world frame, as the grasp sampler sees it (distinct from
// perception's estimated TablePlane): points p with normal_world . p >= offset_m are above
// it. Default: the synth/perception convention, table top z = 0, z up.
struct SupportPlane {
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();  // unit, pointing up
  double offset_m = 0.0;
  double height_of(const Eigen::Vector3d& p_world) const {
    return normal_world.dot(p_world) - offset_m;
  }
};

// ---------------------------------------------------------------------------------------------
// 1) Readers.
// CSV: header exactly
//   score,width,height,depth,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz,object_id
// (r = rotation row-major, t = translation, metres), or no header line at all: then every line is
// the 17 numbers of GraspNet's GraspGroup.grasp_group_array (np.savetxt(..., delimiter=",")).
// object_id is kept as text (an integer-valued number is written as an integer; -1 = none).
// JSON: {"frame": "graspnet" | "tasc" (optional, default "graspnet"),
//        "grasps": [{"score", "width", "height"?, "depth"?, "rotation": 3x3 (nested, row-major),
//                    "translation": [x, y, z], "object_id"?: number or string}, ...]}
// "tasc" means the rotation is already in our grasp frame (z = approach).
// Poses stay in the file's frame (AnyGrasp: the camera frame); use transform_grasps to move them.
struct GraspReadOptions {
  // Rotation block accepted when R^T R = I, det = +1 within this (float32 exports: ~1e-6); it is
  // then projected onto SO(3) exactly.
  double rotation_tolerance = 1e-4;
  // A width above this is an InputError naming the line (default), or the row is dropped when
  // drop_too_wide is set (GraspNet's planners propose widths up to 0.1 m).
  double max_width_m = kFrankaHandMaxOpening_m;
  bool drop_too_wide = false;
  // GraspNet draws the fingers from the centre back to centre + depth * approach (the fingertip
  // end). By default the TCP is the file's translation (the centre, where the object sits); with
  // this set, the TCP is moved to translation + (depth - tcp_to_fingertip_m) * approach so that the
  // Franka fingertips end where GraspNet's do (pads centred on the TCP: half the pad length).
  bool match_fingertip_depth = false;
  double tcp_to_fingertip_m = 0.00875;
};
// Throws InputError(file, "line N, column 'c'" / JSON pointer, expected) on: missing file, wrong
// header or column count, a non-finite or malformed number, a negative width/height/depth, a
// rotation that is not one, a width over the limit (unless dropped), an unknown "frame".
std::vector<GraspCandidate> read_grasps_csv(const std::filesystem::path& path,
                                            const GraspReadOptions& options = {});
std::vector<GraspCandidate> read_grasps_json(const std::filesystem::path& path,
                                             const GraspReadOptions& options = {});
// The rotation change from GraspNet's gripper frame to ours (see the top of this file):
// R_ours = R_graspnet * graspnet_from_tasc_rotation().
Eigen::Matrix3d graspnet_from_tasc_rotation();
// world_from_grasp <- world_from_file * file_from_grasp for every candidate.
std::vector<GraspCandidate> transform_grasps(const std::vector<GraspCandidate>& candidates,
                                             const Pose& world_from_file);

// ---------------------------------------------------------------------------------------------
// 2) Antipodal sampler on an object point cloud.
struct AntipodalOptions {
  FrankaHandModel hand;
  int normal_neighbours = 16;        // k nearest neighbours for the PCA normal (PCL)
  int max_attempts = 2000;           // first-contact samples drawn
  int max_grasps = 200;              // stop when this many grasps were accepted
  double friction_angle_rad = 0.26;  // ~15 deg: both normals within this of the closing line
  double min_width_m = 0.004;        // thinner pinches are rejected
  // Second contact: object points within this distance of the closing line through contact 1.
  double line_tolerance_m = 0.003;
  int approach_samples = 12;  // approach directions tried per contact pair (about y)
  int depth_samples = 3;      // contact depths on the pad tried per approach (>= 1)
  // Approaches from below the horizontal (z pointing up by more than this) are not tried.
  double max_approach_elevation_rad = 0.35;
  double table_margin_m = 0.002;  // every hand-box corner stays this far above the table
  std::string object;             // label copied into GraspCandidate::object

  void validate() const;  // InputError("AntipodalOptions", field, ...)
};

// object_points_world: the object's points (3 x N, world frame, NaN columns ignored), N >= the
// neighbour count; scene_points_world: everything the hand must not touch (may include the
// object's own points, which is the usual case; 3 x M, may be empty). For each accepted contact
// pair (p1, p2) the grasp has y = (p2 - p1)/|p2 - p1|, width = |p2 - p1|, the approach z the
// first collision-free one among approach_samples directions about y ordered by how close they
// are to straight down (-table normal), and TCP = (p1 + p2)/2 - contact_depth_m z, the depth
// raised in depth_samples steps over [0, pad_length/2 - 1 mm] only while the hand touches the
// table. Score = min of the two |cos| between the contact normals and the closing line, in
// [cos(friction), 1]. Deterministic for a seed; grasps are in the order they were accepted. Throws
// InputError("antipodal", ...) for too few points.
std::vector<GraspCandidate> sample_antipodal_grasps(const Eigen::Matrix3Xd& object_points_world,
                                                    const Eigen::Matrix3Xd& scene_points_world,
                                                    const SupportPlane& table,
                                                    const AntipodalOptions& options,
                                                    std::uint64_t seed);

// The scene points the hand must not touch, indexed once (a PCL octree) for the hand-box checks:
// scene preparation builds one per scene and samples every node's grasps against it. NaN columns
// are ignored; an empty scene has nothing inside any box.
class HandObstacles {
 public:
  explicit HandObstacles(const Eigen::Matrix3Xd& scene_points_world);
  ~HandObstacles();
  HandObstacles(HandObstacles&&) noexcept;
  HandObstacles& operator=(HandObstacles&&) noexcept;
  // True when a scene point lies strictly inside box b (grasp frame) of a hand at
  // world_from_grasp.
  bool any_inside(const Pose& world_from_grasp, const HandBox& b) const;

 private:
  struct Index;
  std::unique_ptr<Index> index_;
};

// The same sampler against a prepared obstacle index (identical grasps to passing its points).
std::vector<GraspCandidate> sample_antipodal_grasps(const Eigen::Matrix3Xd& object_points_world,
                                                    const HandObstacles& scene,
                                                    const SupportPlane& table,
                                                    const AntipodalOptions& options,
                                                    std::uint64_t seed);

// True when any scene point lies inside a hand box of the candidate, or a box corner is below
// table + margin. The same test the sampler uses, exposed for checks on imported grasps.
bool hand_collides(const GraspCandidate& candidate, const Eigen::Matrix3Xd& scene_points_world,
                   const SupportPlane& table, const FrankaHandModel& hand,
                   double table_margin_m = 0.0);

// ---------------------------------------------------------------------------------------------
// 3) Thinning, flips, reachability.
// Distance used by the farthest point sampling: |p_i - p_j| + rotation_weight_m * angle(R_i, R_j)
// (rotation_weight_m = 0: positions only).
double grasp_distance(const GraspCandidate& a, const GraspCandidate& b,
                      double rotation_weight_m = 0.0);
// Greedy farthest point sampling to K: the first pick is uniform from Rng(seed), then repeatedly
// the candidate farthest (max of min distance) from those picked, ties to the lower index. All of
// them when K >= size. Output keeps the pick order.
std::vector<GraspCandidate> farthest_point_subset(const std::vector<GraspCandidate>& candidates,
                                                  std::size_t K, std::uint64_t seed,
                                                  double rotation_weight_m = 0.0);
inline constexpr std::size_t kDefaultGraspSubsetSize = 5;

// The jaw flip: the same grasp turned by pi about its approach axis (z): same TCP, y -> -y.
GraspCandidate jaw_flipped(const GraspCandidate& candidate);
// [c0, flip(c0), c1, flip(c1), ...]: the twin of entry i is entry i ^ 1. Candidates already
// marked flipped are copied as they are (no double flip).
std::vector<GraspCandidate> with_jaw_flips(const std::vector<GraspCandidate>& candidates);

// Pre-grasp: pregrasp_distance_m back along the approach axis (the authors use 0.07 m).
inline constexpr double kDefaultPregraspDistance_m = 0.07;
Pose pregrasp_pose(const GraspCandidate& candidate,
                   double pregrasp_distance_m = kDefaultPregraspDistance_m);

struct ReachabilityOptions {
  Pose base_from_world = Pose::Identity();  // synth scenes: world = FR3 base frame
  // Also require the pre-grasp pose to be reachable (default: yes, the hand comes from there).
  bool check_pregrasp = true;
  double pregrasp_distance_m = kDefaultPregraspDistance_m;
  // Per-pose IK; fewer seeds than the IK default, since an unreachable grasp costs all of them.
  InverseKinematicsOptions ik = [] {
    InverseKinematicsOptions o;
    o.max_seeds = 8;
    return o;
  }();
};
struct ReachableGrasp {
  std::size_t input_index = 0;  // index into the candidates passed in
  Vector7d q_grasp_rad = Vector7d::Zero();
  Vector7d q_pregrasp_rad = Vector7d::Zero();  // zero when not checked
};
// Keeps the candidates whose grasp pose (and pre-grasp, when asked) FR3 IK reaches within the
// limits. IK of the pre-grasp starts from q_seed_rad, that of the grasp from the pre-grasp
// solution (the way the hand gets there). `details` (optional) receives one entry per kept one.
std::vector<GraspCandidate> reachable_grasps(const std::vector<GraspCandidate>& candidates,
                                             const Fr3Model& model, const Vector7d& q_seed_rad,
                                             const ReachabilityOptions& options = {},
                                             std::vector<ReachableGrasp>* details = nullptr);

// ---------------------------------------------------------------------------------------------
// 4) Choice.
struct GraspChoice {
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::size_t index = kNone;  // into the candidates; kNone when there were none
  double rotation_rad = std::numeric_limits<double>::infinity();  // geodesic angle, [0, pi]
};
// The candidate whose orientation is the smallest geodesic rotation away from the current TCP
// orientation R_world_from_tcp (world_from_tcp.linear()); ties to the lower index. Pass the list
// with flips (with_jaw_flips) to choose among both twins.
GraspChoice choose_least_rotation(const std::vector<GraspCandidate>& candidates,
                                  const Eigen::Matrix3d& R_world_from_tcp);
// The authors' rule (tasc.md): the candidate whose TCP is nearest the current TCP position, then
// whichever of it and its jaw flip needs the smaller rotation (angle = 2 acos |q1 . q2|).
// `candidates` without flips; the returned index refers to with_jaw_flips(candidates).
GraspChoice choose_reference(const std::vector<GraspCandidate>& candidates,
                             const Pose& world_from_tcp);

}  // namespace tasc
