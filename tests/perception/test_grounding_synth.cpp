// Grounding against the synthetic ground truth (independent: meshes and poses chosen by the
// generator, never by the code under test). Small images, sensor noise on.
#include <gtest/gtest.h>

#include <cmath>

#include "perception/overlap.hpp"
#include "tasc/core/error.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/synth/generate.hpp"

namespace {

using tasc::GroundedObject;
using tasc::GroundingOptions;
using tasc::GroundingResult;
using tasc::Scene;

constexpr double kPi = 3.14159265358979323846;
double deg(double rad) { return rad * 180.0 / kPi; }
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return deg(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
}

Scene make_scene(std::uint64_t seed, const std::vector<std::string>& objects,
                 const std::string& view = "top", int width = 640, int height = 480) {
  tasc::SynthOptions o;
  o.seed = seed;
  o.objects = objects;
  o.camera.view = view;
  o.camera.width_px = width;
  o.camera.height_px = height;
  o.noise.enabled = true;
  o.threads = 1;
  return tasc::generate_synthetic_scene(o, "synth_" + std::to_string(seed)).scene;
}

// Visible area of a truth object: sum over its mask pixels with depth of (z/fx)(z/fy) — the same
// quantity GroundingOptions::min_visible_area_m2 bounds, computed here from the truth mask.
double visible_area_m2(const Scene& s, const tasc::ObjectMask& m) {
  double a = 0.0;
  for (std::size_t i = 0; i < m.mask.size(); ++i)
    if (m.mask[i] && s.depth.raw[i] != 0) {
      const double z = s.depth.raw[i] / s.depth.depth_scale;
      a += (z / s.camera.K(0, 0)) * (z / s.camera.K(1, 1));
    }
  return a;
}

const tasc::ObjectTruth& truth_of(const Scene& s, const std::string& name) {
  for (const auto& t : s.truth->objects)
    if (t.name == name) return t;
  throw std::runtime_error("no truth " + name);
}

using tasc::test::best_overlap;

void expect_canonical_axes(const GroundedObject& g) {
  const Eigen::Matrix3d& A = g.axes_world;
  EXPECT_NEAR((A.transpose() * A - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9) << g.label;
  EXPECT_NEAR(A.determinant(), 1.0, 1e-9) << g.label << " not right-handed";
  EXPECT_GT(A(0, 0), 0.0) << g.label << " sign rule: axis 0 has positive world x";
}

// Elongated objects (in-plane aspect >= 1.6): their axis 0 is well defined. In the library these
// are banana, hammer, marker, peg_block, box, tube (and scale at 1.27 is not).
bool elongated(const tasc::ObjectTruth& t) { return t.size_m(0) >= 1.6 * t.size_m(1); }

struct Case {
  std::uint64_t seed;
  std::vector<std::string> objects;
};
const std::vector<Case> kCases = {
    {1, {"banana", "hammer", "mug", "marker", "plate", "peg_block"}},
    {2, {"box", "can", "bottle", "bowl", "cup", "tube"}},
    {3, {"banana", "box", "can", "marker", "mug"}},
};

}  // namespace

TEST(GroundingSynth, GeometricFindsEveryVisibleObjectWithCentreAndAxes) {
  for (const Case& cs : kCases) {
    const Scene s = make_scene(cs.seed, cs.objects);
    GroundingOptions o;
    const GroundingResult r = tasc::ground_objects(s, o);
    ASSERT_TRUE(r.table.has_value());
    EXPECT_FALSE(r.world_from_table);
    EXPECT_NEAR(r.table->height_m, s.truth->table_height_m, 0.003);
    EXPECT_LT(angle_deg(r.table->normal_world, Eigen::Vector3d::UnitZ()), 1.0);
    std::size_t expected = 0;
    std::vector<int> used(r.objects.size(), 0);
    for (const tasc::ObjectMask& m : s.masks) {
      if (visible_area_m2(s, m) < o.min_visible_area_m2 * 1.5) continue;  // margin over the limit
      ++expected;
      const int k = best_overlap(r.objects, m);
      ASSERT_GE(k, 0) << "seed " << cs.seed << ": " << m.object << " not found";
      ++used[static_cast<std::size_t>(k)];
      const GroundedObject& g = r.objects[static_cast<std::size_t>(k)];
      const tasc::ObjectTruth& t = truth_of(s, m.object);
      const Eigen::Vector3d err = g.centre_world - t.world_from_object.translation();
      // Every object, the cup's 3 mm rim included (under 2 px wide at 640 px), meets 1 cm.
      EXPECT_LE(err.norm(), 0.01) << "seed " << cs.seed << " " << m.object << " centre error "
                                  << err.transpose();
      expect_canonical_axes(g);
      EXPECT_LT(angle_deg(g.axes_world.col(2), Eigen::Vector3d::UnitZ()), 3.0) << m.object;
      if (elongated(t)) {
        const double a = angle_deg(g.axes_world.col(0), t.axes_world().col(0));
        EXPECT_LT(std::min(a, 180.0 - a), 5.0)
            << "seed " << cs.seed << " " << m.object << " axis 0";
      }
    }
    EXPECT_EQ(r.objects.size(), expected) << "seed " << cs.seed;  // one cluster per object
    for (int u : used) EXPECT_LE(u, 1) << "two truth objects merged into one cluster";
  }
}

TEST(GroundingSynth, MasksPathCentresWithinOneCentimetre) {
  for (const Case& cs : kCases) {
    const Scene s = make_scene(cs.seed, cs.objects);
    GroundingOptions o;
    o.segmentation = tasc::Segmentation::kMasks;
    o.outlier_removal = cs.seed == 2
                            ? tasc::OutlierRemoval::kPcl
                            : tasc::OutlierRemoval::kGrid;  // both outlier filters on real data
    const GroundingResult r = tasc::ground_objects(s, o);
    ASSERT_EQ(r.objects.size(), s.masks.size());
    for (const GroundedObject& g : r.objects) {
      const tasc::ObjectTruth& t = truth_of(s, g.label);
      EXPECT_LT((g.centre_world - t.world_from_object.translation()).norm(), 0.01) << g.label;
      expect_canonical_axes(g);
    }
  }
}

TEST(GroundingSynth, MasksPathStandsAStackedObjectOnTheOneUnderIt) {
  // A box on a scale and a box on a box (the generator rests each child 0.5 mm above its parent's
  // top), oblique view: with the truth masks each child's centre is within 1 cm of the truth (its
  // frame used to start at the table: z 11-25 mm low). Not asserted, measured in the top view of
  // the same seeds: box_3 hides most of box_2, whose visible footprint then does not contain
  // box_3's centroid (21-24 mm low), and seed 11's scale next to box_1 has a median height of
  // 0.77 x its top (two levels: body and platform), under stacked_top_fraction (10.7 mm low).
  for (const std::string view : {"oblique"})
    for (std::uint64_t seed : {11u, 12u}) {
      tasc::SynthOptions o;
      o.seed = seed;
      o.objects = {"scale", "box", "box", "box"};
      o.camera.view = view;
      o.noise.enabled = true;
      o.threads = 1;
      o.layout = tasc::SynthLayout::clutter;
      o.clutter.stacked = {{"box_1", "scale"}, {"box_3", "box_2"}};
      const Scene s = tasc::generate_synthetic_scene(o, "stacked").scene;
      GroundingOptions go;
      go.segmentation = tasc::Segmentation::kMasks;
      const GroundingResult r = tasc::ground_objects(s, go);
      ASSERT_EQ(r.objects.size(), s.masks.size());
      for (const GroundedObject& g : r.objects) {
        if (g.label != "box_1" && g.label != "box_3") continue;  // the children
        const tasc::ObjectTruth& t = truth_of(s, g.label);
        EXPECT_LT((g.centre_world - t.world_from_object.translation()).norm(), 0.01)
            << view << " seed " << seed << " " << g.label << " centre error "
            << (g.centre_world - t.world_from_object.translation()).transpose();
      }
    }
}

TEST(GroundingSynth, WorldFrameFromTheTableWhenThePoseIsUnknown) {
  Scene s = make_scene(3, kCases[2].objects, "oblique");
  const tasc::Pose truth_world_from_cam = *s.camera.world_from_cam;
  const GroundingResult known = tasc::ground_objects(s, {});
  s.camera.world_from_cam.reset();
  const GroundingResult r = tasc::ground_objects(s, {});
  ASSERT_TRUE(r.world_from_table);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_NEAR(r.table->height_m, 0.0, 1e-9);
  EXPECT_NEAR((r.table->normal_world - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
  // The estimated up direction, seen from the camera, is the true world z seen from the camera.
  const Eigen::Vector3d up_cam_est =
      r.world_from_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_cam_truth =
      truth_world_from_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(angle_deg(up_cam_est, up_cam_truth), 1.0);
  // x = image up (camera -y) projected on the table: in the plane of image-up and the normal.
  const Eigen::Vector3d x_cam = r.world_from_cam.linear().transpose() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x_cam.dot(up_cam_est.cross(Eigen::Vector3d(0, -1, 0)).normalized()), 0.0, 1e-9);
  EXPECT_GT(x_cam.dot(Eigen::Vector3d(0, -1, 0)), 0.0);
  // Same objects, rigidly moved: pairwise centre distances agree with the truth within 1.5 cm.
  ASSERT_EQ(r.objects.size(), known.objects.size());
  for (std::size_t a = 0; a < r.objects.size(); ++a)
    for (std::size_t b = a + 1; b < r.objects.size(); ++b)
      EXPECT_NEAR((r.objects[a].centre_world - r.objects[b].centre_world).norm(),
                  (known.objects[a].centre_world - known.objects[b].centre_world).norm(), 0.015);
}

TEST(GroundingSynth, ObliqueViewCentres) {
  // Oblique views see one side only; the table-extended box still recovers centres. Measured
  // tolerance here is 2 cm (measured 1.7 cm, docs/perception.md); the 1 cm acceptance is on top
  // views.
  const Scene s = make_scene(3, kCases[2].objects, "oblique");
  const GroundingResult r = tasc::ground_objects(s, {});
  for (const tasc::ObjectMask& m : s.masks) {
    if (visible_area_m2(s, m) < 0.0015) continue;
    const int k = best_overlap(r.objects, m);
    ASSERT_GE(k, 0) << m.object;
    const tasc::ObjectTruth& t = truth_of(s, m.object);
    EXPECT_LT(
        (r.objects[static_cast<std::size_t>(k)].centre_world - t.world_from_object.translation())
            .norm(),
        0.02)
        << m.object;
  }
}

TEST(GroundingSynth, ObbOptionGivesRightHandedTascAxes) {
  const Scene s = make_scene(2, kCases[1].objects, "top", 320, 240);
  GroundingOptions o;
  o.axes = tasc::ObjectAxes::kObb;
  const GroundingResult r = tasc::ground_objects(s, o);
  ASSERT_FALSE(r.objects.empty());
  for (const GroundedObject& g : r.objects) {
    expect_canonical_axes(g);
    EXPECT_GT(g.axes_world(2, 2), 0.0);
    EXPECT_GE(g.extents_m(0), g.extents_m(1)) << "axis 0 is the longer in-plane box side";
    // Every point lies inside the box.
    for (Eigen::Index i = 0; i < g.points_world.cols(); ++i) {
      const Eigen::Vector3d q = g.axes_world.transpose() * (g.points_world.col(i) - g.centre_world);
      for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(q(c)), 0.5 * g.extents_m(c) + 1e-6);
    }
  }
}

TEST(GroundingSynth, DeterministicAcrossRuns) {
  const Scene s = make_scene(1, kCases[0].objects, "top", 320, 240);
  const GroundingResult a = tasc::ground_objects(s, {}), b = tasc::ground_objects(s, {});
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t k = 0; k < a.objects.size(); ++k) {
    EXPECT_EQ(a.objects[k].pixels, b.objects[k].pixels);
    EXPECT_EQ(a.objects[k].centre_world, b.objects[k].centre_world);
  }
}

TEST(GroundingSynth, OptionalNormalAndColourCutsStillFindTheObjects) {
  // The optional cuts may only split, never merge: every visible object is still the best
  // overlap of some cluster, and no cluster straddles two objects' masks substantially.
  const Scene s = make_scene(3, kCases[2].objects, "top", 320, 240);
  GroundingOptions o;
  o.normal_angle_deg = 35.0;
  o.colour_distance = 120.0;
  const GroundingResult r = tasc::ground_objects(s, o);
  for (const tasc::ObjectMask& m : s.masks) {
    if (visible_area_m2(s, m) < 1.5 * o.min_visible_area_m2) continue;
    EXPECT_GE(best_overlap(r.objects, m), 0) << m.object;
  }
  for (const GroundedObject& g : r.objects) {
    std::size_t best = 0;
    for (const tasc::ObjectMask& m : s.masks) {
      std::size_t n = 0;
      for (std::uint32_t px : g.pixels) n += m.mask[px] ? 1 : 0;
      best = std::max(best, n);
    }
    EXPECT_GT(static_cast<double>(best), 0.9 * static_cast<double>(g.pixels.size())) << g.label;
  }
}
