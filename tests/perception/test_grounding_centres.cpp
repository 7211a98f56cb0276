// Issue 4's acceptance line for geometric grounding: on noisy 640x480 synthetic scenes every
// object whose visible area is above the documented minimum (GroundingOptions::
// min_visible_area_m2) is found, one cluster per object, with its centre within 1 cm of the
// ground-truth pose. The scenes are those of datasets/robustness.json and datasets/sim-tasks.json
// where grounding used to fail (same seeds, generated in process): thin cup rims broken into
// arcs, a mug whose PCA axes missed its handle, a peg whose top was lost, a marker lying between
// a hammer's handle and head that was merged into the hammer; and one more cup scene. The truth
// (poses, masks, sizes) comes from the generator, never from the code under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "perception/overlap.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/synth/generate.hpp"

namespace {

using tasc::GroundedObject;
using tasc::Scene;

struct Case {
  std::string id;  // the dataset scene it reproduces
  std::uint64_t seed;
  std::string task;  // or n_objects, or objects
  int n_objects;
  std::string focus;  // the category that used to fail
  std::vector<std::string> objects = {};
};

const std::vector<Case> kCases = {
    {"robustness n10-05", 10005, "", 10, "cup"},
    {"robustness n10-07", 10007, "", 10, "cup"},
    {"robustness n06-04", 6004, "", 6, "mug"},
    {"sim-tasks banana-plate-00", 100, "banana-plate", 0, "peg_block"},
    {"sim-tasks hammer-peg-08", 308, "hammer-peg", 0, "peg_block"},
    {"sim-tasks banana-plate-07", 107, "banana-plate", 0, "marker"},
    // Not from a dataset: a cup near the image centre whose rim loses arcs of under
    // min_cluster_px to dropouts wider than the link window (9.2 mm before fragments joined).
    {"two cups, seed 89002",
     89002,
     "",
     0,
     "cup",
     {"cup", "mug", "cup", "bowl", "can", "marker", "hammer"}},
};

Scene make_scene(const Case& c) {
  tasc::SynthOptions o;  // as the manifests' defaults: top view, 640x480, noise on
  o.seed = c.seed;
  o.task = c.task;
  o.n_objects = c.n_objects;
  o.objects = c.objects;
  o.camera.view = "top";
  o.camera.width_px = 640;
  o.camera.height_px = 480;
  o.noise.enabled = true;
  o.threads = 0;  // all cores: the rendering dominates the test's time; images do not depend on it
  return tasc::generate_synthetic_scene(o, c.id).scene;
}

Eigen::Vector3d pixel_world(const Scene& s, std::size_t i) {
  const double z = s.depth.raw[i] / s.depth.depth_scale;
  const double u = static_cast<double>(i % static_cast<std::size_t>(s.depth.width_px));
  const double v = static_cast<double>(i / static_cast<std::size_t>(s.depth.width_px));
  const Eigen::Vector3d p_cam((u - s.camera.K(0, 2)) * z / s.camera.K(0, 0),
                              (v - s.camera.K(1, 2)) * z / s.camera.K(1, 1), z);
  return *s.camera.world_from_cam * p_cam;
}

// Fronto-parallel area (z/fx)(z/fy) summed over the truth mask's pixels with a depth reading:
// the quantity min_visible_area_m2 bounds. `keep` selects pixels by their world point.
template <class Keep>
double visible_area_m2(const Scene& s, const tasc::ObjectMask& m, Keep keep) {
  double a = 0.0;
  for (std::size_t i = 0; i < m.mask.size(); ++i)
    if (m.mask[i] && s.depth.raw[i] != 0 && keep(pixel_world(s, i))) {
      const double z = s.depth.raw[i] / s.depth.depth_scale;
      a += (z / s.camera.K(0, 0)) * (z / s.camera.K(1, 1));
    }
  return a;
}
double visible_area_m2(const Scene& s, const tasc::ObjectMask& m) {
  return visible_area_m2(s, m, [](const Eigen::Vector3d&) { return true; });
}

const tasc::ObjectTruth& truth_of(const Scene& s, const std::string& name) {
  for (const auto& t : s.truth->objects)
    if (t.name == name) return t;
  throw std::runtime_error("no truth " + name);
}
const tasc::ObjectMask& mask_of(const Scene& s, const std::string& name) {
  for (const auto& m : s.masks)
    if (m.object == name) return m;
  throw std::runtime_error("no mask " + name);
}

// Image box (u0, v0, u1, v1) of a truth mask.
Eigen::Vector4d mask_box(const Scene& s, const tasc::ObjectMask& m) {
  Eigen::Vector4d b(1e9, 1e9, -1e9, -1e9);
  for (std::size_t i = 0; i < m.mask.size(); ++i)
    if (m.mask[i]) {
      const double u = static_cast<double>(i % static_cast<std::size_t>(s.depth.width_px));
      const double v = static_cast<double>(i / static_cast<std::size_t>(s.depth.width_px));
      b << std::min(b(0), u), std::min(b(1), v), std::max(b(2), u), std::max(b(3), v);
    }
  return b;
}

using tasc::test::best_overlap;

// The scenes are the hard cases they claim to be (so that passing means something).
void expect_case_is_hard(const Scene& s, const Case& c) {
  const tasc::GroundingOptions o;
  bool present = false;
  for (const auto& t : s.truth->objects) present |= t.category == c.focus;
  ASSERT_TRUE(present) << c.id << " has no " << c.focus;
  if (c.focus == "peg_block") {
    // The peg's top alone (points above the block) is below the minimum visible area, so it is
    // found only when merged into its block.
    const tasc::ObjectTruth& t = truth_of(s, "peg_block");
    const double block_top =
        t.world_from_object.translation().z() - 0.5 * t.size_m(2) + t.shape_params.at("height");
    const double peg_area =
        visible_area_m2(s, mask_of(s, "peg_block"),
                        [&](const Eigen::Vector3d& p) { return p.z() > block_top + 0.01; });
    EXPECT_GT(peg_area, 0.0) << c.id;
    EXPECT_LT(peg_area, o.min_visible_area_m2) << c.id;
  }
  if (c.focus == "marker") {
    // The marker's image box overlaps the hammer's by at least half of its own area, while their
    // footprints stay apart (the generator keeps footprints >= 2 cm apart).
    const Eigen::Vector4d a = mask_box(s, mask_of(s, "marker")),
                          b = mask_box(s, mask_of(s, "hammer"));
    const double iw = std::min(a(2), b(2)) - std::max(a(0), b(0)) + 1,
                 ih = std::min(a(3), b(3)) - std::max(a(1), b(1)) + 1;
    EXPECT_GE(std::max(iw, 0.0) * std::max(ih, 0.0), 0.5 * (a(2) - a(0) + 1) * (a(3) - a(1) + 1))
        << c.id;
  }
}

}  // namespace

TEST(GroundingCentres, EveryObjectAboveTheMinimumAreaFoundWithinOneCentimetre) {
  const tasc::GroundingOptions o;  // the defaults, as build-graph uses them
  std::size_t checked = 0;
  for (const Case& c : kCases) {
    const Scene s = make_scene(c);
    expect_case_is_hard(s, c);
    const tasc::GroundingResult r = tasc::ground_objects(s, o);
    std::vector<int> used(r.objects.size(), 0);
    std::size_t expected = 0;
    for (const tasc::ObjectMask& m : s.masks) {
      if (visible_area_m2(s, m) < o.min_visible_area_m2) continue;  // allowed to be missed
      ++expected;
      const int k = best_overlap(r.objects, m);
      ASSERT_GE(k, 0) << c.id << ": " << m.object << " not found";
      ++used[static_cast<std::size_t>(k)];
      const tasc::ObjectTruth& t = truth_of(s, m.object);
      const Eigen::Vector3d err =
          r.objects[static_cast<std::size_t>(k)].centre_world - t.world_from_object.translation();
      EXPECT_LE(err.norm(), 0.01) << c.id << ": " << m.object << " centre error " << err.transpose()
                                  << " m";
      ++checked;
    }
    EXPECT_EQ(r.objects.size(), expected) << c.id << ": one cluster per object";
    for (std::size_t k = 0; k < used.size(); ++k)
      EXPECT_LE(used[k], 1) << c.id << ": " << r.objects[k].label << " holds two truth objects";
  }
  EXPECT_GE(checked, 51u);  // 10 + 10 + 6 + 3 x 6 + 7 objects, all well above 10 cm^2 in top view
}

TEST(GroundingCentres, MugBoxFollowsItsHandle) {
  // The truth frame of a mug points axis 0 from the body to the handle; its centre is that box's
  // centre, 1.5 cm from the body's axis. The grounded in-plane axes follow the footprint's mirror
  // axis, so axis 0 is parallel to the truth's (up to sign).
  const Scene s = make_scene(kCases[2]);
  const tasc::GroundingResult r = tasc::ground_objects(s, {});
  const int k = best_overlap(r.objects, mask_of(s, "mug"));
  ASSERT_GE(k, 0);
  const Eigen::Vector3d a = r.objects[static_cast<std::size_t>(k)].axes_world.col(0);
  const Eigen::Vector3d t = truth_of(s, "mug").axes_world().col(0);
  EXPECT_GT(std::abs(a.dot(t)), std::cos(5.0 * 3.14159265358979323846 / 180.0));
}
