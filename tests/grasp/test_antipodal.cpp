// The antipodal sampler on the synth library's meshes: every grasp's two fingertip contacts lie on
// the mesh surface (brute-force point-to-triangle distance, not the sampler's point cloud), the
// mesh normals there are along the closing line (friction cone), the opening fits the Franka Hand,
// no hand box reaches below the table and no scene point lies inside a hand box (brute force over
// all points, not the sampler's k-d tree), and the output is deterministic for a seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "support/brute_force_geometry.hpp"
#include "support/surface_samples.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/synth/generate.hpp"
#include "tasc/synth/object_library.hpp"

namespace tasc {
namespace {

using test::closest_on_triangle;
using test::sample_surface;

struct SurfaceHit {
  double distance_m = 1e300;
  // max |n . axis| over the triangles within 1 mm of the closest distance (at an edge or a
  // finely tessellated curve, several faces are equally "the surface" there).
  double best_alignment = 0.0;
};

SurfaceHit closest_on_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& axis) {
  SurfaceHit hit;
  std::vector<std::pair<double, double>> per_triangle;  // distance, |n . axis|
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const auto& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const auto& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-14) continue;
    const double d = (closest_on_triangle(p, a, b, c) - p).norm();
    per_triangle.emplace_back(d, std::fabs(n.normalized().dot(axis)));
    hit.distance_m = std::min(hit.distance_m, d);
  }
  for (const auto& [d, al] : per_triangle)
    if (d <= hit.distance_m + 0.001) hit.best_alignment = std::max(hit.best_alignment, al);
  return hit;
}

// The hand boxes written out from the documented geometry (grasp.hpp), not via hand_boxes().
std::array<std::pair<Eigen::Vector3d, Eigen::Vector3d>, 3> documented_boxes(
    const FrankaHandModel& h, double w) {
  const double tip = h.pad_length_m / 2, base = tip - h.finger_length_m, in = w / 2 + h.clearance_m;
  const double hx = h.pad_width_m / 2;
  return {{{Eigen::Vector3d(-hx, -in - h.finger_thickness_m, base), Eigen::Vector3d(hx, -in, tip)},
           {Eigen::Vector3d(-hx, in, base), Eigen::Vector3d(hx, in + h.finger_thickness_m, tip)},
           {Eigen::Vector3d(-h.palm_depth_m / 2, -h.palm_width_m / 2, base - h.palm_height_m),
            Eigen::Vector3d(h.palm_depth_m / 2, h.palm_width_m / 2, base)}}};
}

struct PlacedObject {
  TriangleMesh mesh_world;
  Eigen::Matrix3Xd points_world;
};

PlacedObject place(const std::string& category, const Eigen::Vector3d& xy, double yaw, int n_points,
                   std::uint64_t seed) {
  const ObjectInstance o = make_nominal_object(category);
  const Pose world_from_object =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(xy.x(), xy.y(), o.size_m(2) / 2));
  PlacedObject p;
  p.mesh_world = o.mesh.transformed(world_from_object);
  p.points_world = sample_surface(p.mesh_world, n_points, seed);
  return p;
}

void check_grasps(const std::vector<GraspCandidate>& grasps, const TriangleMesh& mesh,
                  const Eigen::Matrix3Xd& scene, const AntipodalOptions& options,
                  const std::string& what) {
  const SupportPlane table;  // z = 0
  int normals_ok = 0;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    const auto& c = grasps[g];
    SCOPED_TRACE(what + " grasp " + std::to_string(g));
    const Eigen::Matrix3d R = c.world_from_grasp.linear();
    const Eigen::Vector3d t = c.world_from_grasp.translation();
    ASSERT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_NEAR(R.determinant(), 1.0, 1e-9);
    // Opening.
    EXPECT_LE(c.width_m, 0.08);
    EXPECT_LE(c.width_m + 2 * options.hand.clearance_m, 0.08 + 1e-12);
    EXPECT_GE(c.width_m, options.min_width_m);
    // Both fingertip contacts on the mesh surface.
    // The contacts sit on the pads: contact_depth_m along z from the TCP, between the pad centre
    // and the fingertip end.
    EXPECT_GE(c.contact_depth_m, 0.0);
    EXPECT_LE(c.contact_depth_m, options.hand.pad_length_m / 2);
    const Eigen::Vector3d mid = t + c.contact_depth_m * R.col(2);
    const Eigen::Vector3d left = mid - 0.5 * c.width_m * R.col(1),
                          right = mid + 0.5 * c.width_m * R.col(1);
    const SurfaceHit hl = closest_on_mesh(mesh, left, R.col(1)),
                     hr = closest_on_mesh(mesh, right, R.col(1));
    EXPECT_LT(hl.distance_m, 0.002);
    EXPECT_LT(hr.distance_m, 0.002);
    // Mesh normals along the closing line (a margin over the friction angle for PCA normals).
    const double limit = std::cos(options.friction_angle_rad + 0.2);
    if (hl.best_alignment >= limit && hr.best_alignment >= limit) ++normals_ok;
    // Approach not from below.
    EXPECT_LE(R.col(2).z(), std::sin(options.max_approach_elevation_rad) + 1e-12);
    // Hand boxes: every corner above the table, no scene point inside.
    for (const auto& [lo, hi] : documented_boxes(options.hand, c.width_m)) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                                     (k & 4) ? hi.z() : lo.z());
        EXPECT_GE((c.world_from_grasp * corner).z(), options.table_margin_m - 1e-12);
      }
      int inside = 0;
      for (Eigen::Index i = 0; i < scene.cols(); ++i) {
        const Eigen::Vector3d p = c.world_from_grasp.inverse() * Eigen::Vector3d(scene.col(i));
        // float32 inside PCL: allow 1e-6 m.
        if ((p.array() > lo.array() + 1e-6).all() && (p.array() < hi.array() - 1e-6).all())
          ++inside;
      }
      EXPECT_EQ(inside, 0);
    }
  }
  // Nearly every grasp is antipodal on the true surface (PCA normals near edges can tilt).
  EXPECT_GE(normals_ok, static_cast<int>(0.9 * static_cast<double>(grasps.size()))) << what;
}

class AntipodalOnMeshes : public ::testing::TestWithParam<std::string> {};

TEST_P(AntipodalOnMeshes, ContactsOnSurfaceFitTheHandAndAvoidTableAndScene) {
  const std::string category = GetParam();
  const PlacedObject obj = place(category, Eigen::Vector3d(0.5, 0.0, 0.0), 0.4, 2500, 7);
  // A neighbour 0.12 m away, in the scene cloud only: grasps must not hit it either.
  const PlacedObject other = place("box", Eigen::Vector3d(0.5, 0.13, 0.0), 0.0, 2500, 8);
  Eigen::Matrix3Xd scene(3, obj.points_world.cols() + other.points_world.cols());
  scene << obj.points_world, other.points_world;
  AntipodalOptions options;
  options.object = category;
  options.max_attempts = 600;
  options.max_grasps = 60;
  const auto grasps = sample_antipodal_grasps(obj.points_world, scene, SupportPlane{}, options, 3);
  ASSERT_GE(grasps.size(), 5u) << category;
  for (const auto& g : grasps) EXPECT_EQ(g.object, category);
  check_grasps(grasps, obj.mesh_world, scene, options, category);
}

INSTANTIATE_TEST_SUITE_P(Categories, AntipodalOnMeshes,
                         ::testing::Values("can", "mug", "marker", "banana", "bottle", "cup"));

// A rendered single-view scene (the paper's Marker-Mug task layout): the object clouds come from
// the depth image and the masks, the scene cloud is every depth pixel (table included).
TEST(Antipodal, OnAGeneratedScenesCloud) {
  SynthOptions o;
  o.seed = 4;
  o.task = "marker-mug";
  o.camera.view = "oblique";
  o.camera.width_px = 424;
  o.camera.height_px = 318;
  o.noise.enabled = false;
  o.threads = 1;
  const GeneratedScene g = generate_synthetic_scene(o, "grasp_test");
  DepthToCloudOptions co;
  co.organized = true;
  co.with_rgb = false;
  co.frame = CloudFrame::kWorld;
  const PointCloud cloud = depth_to_cloud(g.scene, co);
  std::vector<Eigen::Index> valid;
  for (Eigen::Index i = 0; i < cloud.points.cols(); ++i)
    if (cloud.points.col(i).allFinite()) valid.push_back(i);
  Eigen::Matrix3Xd scene(3, static_cast<Eigen::Index>(valid.size()));
  for (std::size_t k = 0; k < valid.size(); ++k)
    scene.col(static_cast<Eigen::Index>(k)) = cloud.points.col(valid[k]);
  std::size_t total = 0;
  for (const SceneObject& obj : g.objects) {
    const ObjectMask* mask = nullptr;
    for (const auto& m : g.scene.masks)
      if (m.object == obj.name) mask = &m;
    ASSERT_NE(mask, nullptr) << obj.name;
    std::vector<Eigen::Index> cols;
    for (std::size_t i = 0; i < mask->mask.size(); ++i)
      if (mask->mask[i] && cloud.points.col(static_cast<Eigen::Index>(i)).allFinite())
        cols.push_back(static_cast<Eigen::Index>(i));
    if (cols.size() < 50) continue;
    Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(cols.size()));
    for (std::size_t k = 0; k < cols.size(); ++k)
      points.col(static_cast<Eigen::Index>(k)) = cloud.points.col(cols[k]);
    AntipodalOptions options;
    options.object = obj.name;
    options.max_attempts = 300;
    options.max_grasps = 30;
    const auto grasps = sample_antipodal_grasps(points, scene, SupportPlane{}, options, 1);
    total += grasps.size();
    ::testing::Test::RecordProperty(obj.name + "_grasps", static_cast<int>(grasps.size()));
    check_grasps(grasps, obj.object.mesh.transformed(obj.world_from_object), scene, options,
                 obj.name);
  }
  EXPECT_GT(total, 10u);
}

// The whole grasp-phase chain as the assistance uses it: sample, thin to 5, add flips, keep the
// FR3-reachable ones, choose. The choice is the brute-force minimum over what was kept, every
// kept grasp is a member of the flipped subset, and the chosen one's IK reaches it.
TEST(GraspPipeline, SampleThinFlipReachChoose) {
  const PlacedObject mug = place("mug", Eigen::Vector3d(0.5, 0.1, 0.0), 0.3, 2500, 21);
  AntipodalOptions options;
  options.max_attempts = 600;
  const auto sampled =
      sample_antipodal_grasps(mug.points_world, mug.points_world, SupportPlane{}, options, 5);
  ASSERT_GE(sampled.size(), 5u);
  const auto subset = farthest_point_subset(sampled, kDefaultGraspSubsetSize, 5);
  const auto both = with_jaw_flips(subset);
  ASSERT_EQ(both.size(), 10u);
  const Fr3Model model = make_fr3_model();
  std::vector<ReachableGrasp> details;
  const auto kept =
      reachable_grasps(both, model, model.q_home_rad, ReachabilityOptions{}, &details);
  ASSERT_FALSE(kept.empty());
  Fr3Data data;
  const Eigen::Matrix3d R_tcp = forward_kinematics(model, model.q_home_rad, data).linear();
  const GraspChoice c = choose_least_rotation(kept, R_tcp);
  ASSERT_LT(c.index, kept.size());
  double best = 1e9;
  for (const auto& g : kept)
    best = std::min(best, so3_log(R_tcp.transpose() * g.world_from_grasp.linear()).norm());
  EXPECT_NEAR(c.rotation_rad, best, 1e-9);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_EQ(kept[i].world_from_grasp.matrix(),
              both[details[i].input_index].world_from_grasp.matrix());
  }
  const Pose reached = forward_kinematics(model, details[c.index].q_grasp_rad, data);
  EXPECT_LT((reached.translation() - kept[c.index].world_from_grasp.translation()).norm(), 1e-5);
}

TEST(Antipodal, DeterministicForASeedAndSeedDependent) {
  const PlacedObject obj = place("can", Eigen::Vector3d(0.5, 0.0, 0.0), 0.0, 1500, 1);
  AntipodalOptions options;
  options.max_attempts = 200;
  const auto a =
      sample_antipodal_grasps(obj.points_world, obj.points_world, SupportPlane{}, options, 11);
  const auto b =
      sample_antipodal_grasps(obj.points_world, obj.points_world, SupportPlane{}, options, 11);
  const auto c =
      sample_antipodal_grasps(obj.points_world, obj.points_world, SupportPlane{}, options, 12);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].world_from_grasp.matrix(), b[i].world_from_grasp.matrix());
    EXPECT_EQ(a[i].width_m, b[i].width_m);
  }
  bool differs = c.size() != a.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i)
    differs = a[i].world_from_grasp.matrix() != c[i].world_from_grasp.matrix();
  EXPECT_TRUE(differs);
}

TEST(Antipodal, TooWideObjectGivesNoGraspAcrossIt) {
  // A 0.12 m cube: the only antipodal pairs are across 0.12 m (> 0.08), so nothing is accepted.
  TriangleMesh cube;
  const double h = 0.06;
  for (int k = 0; k < 8; ++k)
    cube.vertices.emplace_back((k & 1) ? h : -h, (k & 2) ? h : -h, ((k & 4) ? h : -h) + h);
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& f : faces) cube.triangles.emplace_back(f[0], f[1], f[2]);
  const Eigen::Matrix3Xd pts = sample_surface(cube, 3000, 5);
  AntipodalOptions options;
  options.max_attempts = 300;
  EXPECT_TRUE(sample_antipodal_grasps(pts, pts, SupportPlane{}, options, 1).empty());
}

TEST(Antipodal, RejectsTooFewPointsAndBadOptions) {
  const Eigen::Matrix3Xd few = Eigen::Matrix3Xd::Random(3, 5);
  EXPECT_THROW(sample_antipodal_grasps(few, few, SupportPlane{}, AntipodalOptions{}, 1),
               InputError);
  AntipodalOptions bad;
  bad.friction_angle_rad = -1.0;
  const Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, 100);
  EXPECT_THROW(sample_antipodal_grasps(pts, pts, SupportPlane{}, bad, 1), InputError);
}

TEST(HandCollides, TableAndPointsInsideTheBoxes) {
  GraspCandidate g;
  g.width_m = 0.04;
  // Straight down (z = -world z), TCP 5 mm above the table: the finger tips (pad_length/2 = 8.75 mm
  // below the TCP) reach under the table.
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  g.world_from_grasp = make_pose(R, Eigen::Vector3d(0.5, 0, 0.005));
  const Eigen::Matrix3Xd none(3, 0);
  EXPECT_TRUE(hand_collides(g, none, SupportPlane{}, FrankaHandModel{}));
  g.world_from_grasp.translation().z() = 0.02;
  EXPECT_FALSE(hand_collides(g, none, SupportPlane{}, FrankaHandModel{}));
  // A point between the fingers is fine; one inside the right finger (world y = -0.03: grasp y
  // is -world y) is a collision; one in the palm too.
  Eigen::Matrix3Xd between(3, 1), finger(3, 1), palm(3, 1);
  between << 0.5, 0.0, 0.02;
  finger << 0.5, -(0.02 + 0.004 + 0.006), 0.02;
  palm << 0.5, 0.05, 0.02 + 0.054;
  EXPECT_FALSE(hand_collides(g, between, SupportPlane{}, FrankaHandModel{}));
  EXPECT_TRUE(hand_collides(g, finger, SupportPlane{}, FrankaHandModel{}));
  EXPECT_TRUE(hand_collides(g, palm, SupportPlane{}, FrankaHandModel{}));
}

// The obstacle index (an octree over the scene) answers exactly what testing every point does:
// random hand poses over a random cloud, each box's answer against the brute-force scan of all
// points in the grasp frame; and one index serves any number of queries.
TEST(HandObstacles, AnyInsideAgreesWithTestingEveryPoint) {
  Rng rng(17);
  Eigen::Matrix3Xd cloud(3, 4000);
  for (Eigen::Index i = 0; i < cloud.cols(); ++i)
    cloud.col(i) =
        Eigen::Vector3d(rng.uniform(0.3, 0.7), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.15));
  const HandObstacles index(cloud);
  const std::vector<HandBox> boxes = hand_boxes(FrankaHandModel{}, 0.05);
  int inside = 0, outside = 0;
  for (int q = 0; q < 300; ++q) {
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal())
            .normalized()
            .toRotationMatrix();
    const Pose world_from_grasp = make_pose(
        R, Eigen::Vector3d(rng.uniform(0.2, 0.8), rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.3)));
    const Pose grasp_from_world = world_from_grasp.inverse(Eigen::Isometry);
    for (const HandBox& b : boxes) {
      bool brute = false;
      for (Eigen::Index i = 0; i < cloud.cols() && !brute; ++i) {
        // The index keeps the points as floats: the brute force tests the same values.
        const Eigen::Vector3d p =
            grasp_from_world * cloud.col(i).cast<float>().cast<double>().eval();
        brute = (p.array() > b.lo_grasp.array()).all() && (p.array() < b.hi_grasp.array()).all();
      }
      EXPECT_EQ(index.any_inside(world_from_grasp, b), brute) << "query " << q;
      (brute ? inside : outside)++;
    }
  }
  EXPECT_GT(inside, 50);  // both answers are exercised
  EXPECT_GT(outside, 50);
  EXPECT_FALSE(HandObstacles(Eigen::Matrix3Xd(3, 0)).any_inside(Pose::Identity(), boxes[2]));
}
}  // namespace
}  // namespace tasc
