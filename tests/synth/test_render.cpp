// Renderer and generator: back-projected depth lies on the ground-truth meshes (point-to-mesh
// distance by CGAL's AABB closest point, not the ray cast), the noise changes it by what the noise
// model predicts, masks agree with geometry, and everything is deterministic.
#include <gtest/gtest.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/synth/generate.hpp"

namespace tasc {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Tri = Kernel::Triangle_3;
using Prim = CGAL::AABB_triangle_primitive<Kernel, std::vector<Tri>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Prim>>;

// Point-to-mesh distance for one object in world coordinates.
struct MeshDistance {
  std::vector<Tri> tris;
  std::unique_ptr<Tree> tree;
  explicit MeshDistance(const SceneObject& o) {
    const TriangleMesh m = o.object.mesh.transformed(o.world_from_object);
    for (const auto& t : m.triangles) {
      const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
      if ((b - a).cross(c - a).norm() > 1e-14)
        tris.emplace_back(Kernel::Point_3(a.x(), a.y(), a.z()),
                          Kernel::Point_3(b.x(), b.y(), b.z()),
                          Kernel::Point_3(c.x(), c.y(), c.z()));
    }
    tree = std::make_unique<Tree>(tris.begin(), tris.end());
    tree->accelerate_distance_queries();
  }
  double distance(const Eigen::Vector3d& p) const {
    return std::sqrt(tree->squared_distance(Kernel::Point_3(p.x(), p.y(), p.z())));
  }
  // |cos| of the angle between `dir` and the normal of the closest triangle.
  double incidence(const Eigen::Vector3d& p, const Eigen::Vector3d& dir) const {
    const auto cp = tree->closest_point_and_primitive(Kernel::Point_3(p.x(), p.y(), p.z()));
    const Kernel::Vector_3 n = cp.second->supporting_plane().orthogonal_vector();
    const Eigen::Vector3d ne(n.x(), n.y(), n.z());
    return std::abs(ne.normalized().dot(dir.normalized()));
  }
};

Eigen::Vector3d back_project(const Scene& s, int u, int v, double z) {
  const Eigen::Matrix3d& K = s.camera.K;
  const Eigen::Vector3d p_cam((u - K(0, 2)) * z / K(0, 0), (v - K(1, 2)) * z / K(1, 1), z);
  return *s.camera.world_from_cam * p_cam;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

SynthOptions small_options(std::uint64_t seed, const std::string& view, bool noise) {
  SynthOptions o;
  o.seed = seed;
  o.task = "marker-mug";
  o.camera.view = view;
  o.camera.width_px = 160;
  o.camera.height_px = 120;
  o.noise.enabled = noise;
  o.threads = 2;
  return o;
}

const ObjectMask& mask_of(const Scene& s, const std::string& name) {
  for (const auto& m : s.masks)
    if (m.object == name) return m;
  throw std::runtime_error("no mask " + name);
}

class BackProjection : public ::testing::TestWithParam<std::string> {};

TEST_P(BackProjection, DepthLiesOnTheMeshesAndNoiseMatchesTheModel) {
  const GeneratedScene clean =
      generate_synthetic_scene(small_options(5, GetParam(), false), "clean");
  const GeneratedScene noisy =
      generate_synthetic_scene(small_options(5, GetParam(), true), "noisy");
  const Scene& s = clean.scene;
  const int W = s.camera.width_px, H = s.camera.height_px;
  std::vector<double> d_clean, d_noisy, predicted;
  int edge_pixels = 0, edge_dropped = 0;
  for (std::size_t i = 0; i < clean.objects.size(); ++i) {
    const MeshDistance mesh(clean.objects[i]);
    const ObjectMask& m = mask_of(s, clean.objects[i].name);
    int pixels = 0;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t p = static_cast<std::size_t>(v) * W + u;
        if (!m.mask[p]) continue;
        ++pixels;
        const double z = s.depth.depth_m(u, v);
        ASSERT_GT(z, 0.0);
        const Eigen::Vector3d pw = back_project(s, u, v, z);
        d_clean.push_back(mesh.distance(pw));
        // Independent edge definition: a 4-neighbour belongs to another label.
        bool edge = false;
        for (auto [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int un = u + du, vn = v + dv;
          if (un >= 0 && vn >= 0 && un < W && vn < H &&
              !m.mask[static_cast<std::size_t>(vn) * W + un])
            edge = true;
        }
        const double zn = noisy.scene.depth.depth_m(u, v);
        if (edge) {
          ++edge_pixels;
          edge_dropped += zn == 0.0;
          continue;
        }
        if (zn == 0.0) continue;  // a hole
        d_noisy.push_back(mesh.distance(back_project(s, u, v, zn)));
        // Displacement along the ray by dz (z-depth) moves the point by dz |ray| / z; its
        // distance to the (locally flat) surface is that times |cos(incidence)|; median |N(0,1)|
        // = 0.6745.
        const Eigen::Vector3d ray = pw - s.camera.world_from_cam->translation();
        predicted.push_back(0.6745 * depth_sigma_m(DepthNoiseOptions{}, z) * ray.norm() / z *
                            mesh.incidence(pw, ray));
      }
    EXPECT_GT(pixels, 3) << clean.objects[i].name << " should be visible";
  }
  ASSERT_GT(d_clean.size(), 300u);
  // Noise off: only quantisation (0.05 mm) and tessellation-free exactness remain.
  EXPECT_LT(median(d_clean), 1e-3);
  EXPECT_LT(median(d_clean), 1e-4);
  std::vector<double> sorted = d_clean;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_LT(sorted[sorted.size() * 99 / 100], 2e-4);
  // Noise on: the median distance is what the axial model predicts (within 30 %; interior
  // pixels, so the incidence is that of one surface).
  const double m_noisy = median(d_noisy), m_pred = median(predicted);
  std::printf(
      "[ measured ] %s: median distance clean %.4f mm, noisy %.4f mm (predicted %.4f mm), %d edge "
      "pixels\n",
      GetParam().c_str(), 1e3 * median(d_clean), 1e3 * m_noisy, 1e3 * m_pred, edge_pixels);
  EXPECT_GT(m_noisy, 0.7 * m_pred) << "predicted " << m_pred;
  EXPECT_LT(m_noisy, 1.3 * m_pred) << "predicted " << m_pred;
  EXPECT_GT(m_pred, 3e-4);  // the noise is not negligible at this distance
  // Edge dropouts: probability 0.5 per edge pixel (binomial, generous bounds).
  ASSERT_GT(edge_pixels, 100);
  const double frac = static_cast<double>(edge_dropped) / edge_pixels;
  EXPECT_GT(frac, 0.35);
  EXPECT_LT(frac, 0.7);
}

INSTANTIATE_TEST_SUITE_P(Cameras, BackProjection, ::testing::Values("top", "oblique"));

TEST(Render, TablePixelsLieOnTheTablePlane) {
  const GeneratedScene g = generate_synthetic_scene(small_options(9, "top", false), "t");
  const Scene& s = g.scene;
  int n = 0;
  for (int v = 0; v < s.camera.height_px; v += 3)
    for (int u = 0; u < s.camera.width_px; u += 3) {
      bool object = false;
      for (const auto& m : s.masks)
        object = object || m.mask[static_cast<std::size_t>(v) * s.camera.width_px + u];
      if (object) continue;
      EXPECT_NEAR(back_project(s, u, v, s.depth.depth_m(u, v)).z(), 0.0, 1e-4);
      ++n;
    }
  EXPECT_GT(n, 1000);
  // Top camera 1.0 m above the table: the table centre pixel reads 1.0 m.
  const Eigen::Vector3d c = s.camera.world_from_cam->translation();
  EXPECT_NEAR(c.z(), 1.0, 1e-12);
  EXPECT_LT((s.camera.world_from_cam->linear().col(2) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(Render, MasksAgreeWithGeometry) {
  for (const char* view : {"top", "oblique"}) {
    const GeneratedScene g = generate_synthetic_scene(small_options(21, view, false), "m");
    const Scene& s = g.scene;
    const int W = s.camera.width_px, H = s.camera.height_px;
    std::vector<std::unique_ptr<MeshDistance>> meshes;
    for (const auto& o : g.objects) meshes.push_back(std::make_unique<MeshDistance>(o));
    int checked = 0;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t p = static_cast<std::size_t>(v) * W + u;
        const double z = s.depth.depth_m(u, v);
        if (z == 0.0) continue;
        const Eigen::Vector3d pw = back_project(s, u, v, z);
        for (std::size_t i = 0; i < g.objects.size(); ++i) {
          const bool in_mask = mask_of(s, g.objects[i].name).mask[p] != 0;
          const double d = meshes[i]->distance(pw);
          if (in_mask) {
            EXPECT_LT(d, 1e-3) << view << " " << g.objects[i].name << " at " << u << "," << v;
          }
          // Vice versa: a point on the object's surface (and clearly above the table, where the
          // object's bottom touches it) belongs to its mask.
          if (d < 2e-4 && pw.z() > 2e-3) {
            EXPECT_TRUE(in_mask) << view << " " << g.objects[i].name << " at " << u << "," << v;
            ++checked;
          }
        }
      }
    EXPECT_GT(checked, 300) << view;
  }
}

TEST(Generate, DeterministicForSeedsAndThreadCounts) {
  SynthOptions o = small_options(3, "top", true);
  o.task = "";
  o.n_objects = 6;
  o.threads = 1;
  const Scene a = generate_synthetic_scene(o, "x").scene;
  o.threads = 2;
  const Scene b = generate_synthetic_scene(o, "x").scene;
  o.seed = 4;
  const Scene c = generate_synthetic_scene(o, "x").scene;
  EXPECT_EQ(a.rgb.rgb, b.rgb.rgb);
  EXPECT_EQ(a.depth.raw, b.depth.raw);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  for (std::size_t i = 0; i < a.masks.size(); ++i) EXPECT_EQ(a.masks[i].mask, b.masks[i].mask);
  EXPECT_NE(a.rgb.rgb, c.rgb.rgb);
  EXPECT_NE(a.depth.raw, c.depth.raw);

  // Files: written twice (1 and 2 threads) they are byte-identical; another seed differs.
  test::TempDir dir;
  WriteSceneOptions wo;
  wo.write_labels = true;
  write_scene(a, dir / "a", wo);
  write_scene(b, dir / "b", wo);
  write_scene(c, dir / "c", wo);
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir / "a")) {
    if (!e.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(e.path(), dir / "a");
    EXPECT_EQ(test::slurp(e.path()), test::slurp(dir / "b" / rel)) << rel;
    ++files;
  }
  EXPECT_GE(files, 4);
  EXPECT_NE(test::slurp(dir / "a" / "rgb.png"), test::slurp(dir / "c" / "rgb.png"));
  // And the folder loads back to the same scene.
  EXPECT_TRUE(scenes_equal(load_scene(dir / "a"), a));
}

TEST(Generate, GroundTruthOfTasksAndClutter) {
  SynthOptions o = small_options(1, "top", false);
  o.task = "hammer-peg";
  const Scene s = generate_synthetic_scene(o, "h").scene;
  ASSERT_TRUE(s.truth);
  const SceneTruth& t = *s.truth;
  EXPECT_EQ(t.task, "hammer-peg");
  EXPECT_EQ(t.objects.size(), 6u);
  ASSERT_EQ(t.required.size(), 1u);
  const RelationTruth& req = t.relations[t.required[0]];
  EXPECT_EQ(req.actor, "hammer");
  EXPECT_EQ(req.action, "hit");
  EXPECT_EQ(req.target, "peg_block");
  ASSERT_EQ(req.constraints.size(), 1u);
  EXPECT_EQ(req.constraints[0].actor_axis, 1);
  EXPECT_EQ(req.constraints[0].target_axis, 2);
  EXPECT_EQ(req.constraints[0].sign, -1);
  EXPECT_EQ(t.relations.size(), 5u);  // the authors' five simulation edges
  for (const auto& obj : t.objects) {
    EXPECT_NEAR(obj.world_from_object.translation().z(), obj.size_m.z() / 2, 1e-12);
    if (obj.name == "mug") {
      EXPECT_EQ(obj.role, "both");
    }
    if (obj.name == "plate") {
      EXPECT_EQ(obj.role, "target");
    }
    if (obj.name == "banana") {
      EXPECT_EQ(obj.role, "actor");
    }
  }
  EXPECT_EQ(s.generator.at("seed"), "1");
  EXPECT_NE(s.generator.at("arguments").find("--task hammer-peg"), std::string::npos);

  // Clutter scenes of K categories: K distinct objects with at least one relation required.
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    SynthOptions c = small_options(seed, "top", false);
    c.task = "";
    c.n_objects = 3 + static_cast<int>(seed % 8);
    const Scene cs = generate_synthetic_scene(c, "c").scene;
    EXPECT_EQ(cs.truth->objects.size(), static_cast<std::size_t>(c.n_objects));
    ASSERT_EQ(cs.truth->required.size(), 1u);
    EXPECT_LT(cs.truth->required[0], cs.truth->relations.size());
  }
  // Repeated categories get numbered names.
  SynthOptions r = small_options(2, "top", false);
  r.task = "";
  r.objects = {"can", "can", "bowl"};
  const Scene rs = generate_synthetic_scene(r, "r").scene;
  EXPECT_EQ(rs.truth->objects[0].name, "can_1");
  EXPECT_EQ(rs.truth->objects[1].name, "can_2");
  EXPECT_EQ(rs.truth->relations.size(), 2u);
  // Bad requests are usage errors.
  r.objects = {"nail"};
  EXPECT_THROW(generate_synthetic_scene(r, "r"), UsageError);
  r.objects.clear();
  r.n_objects = 1;
  EXPECT_THROW(generate_synthetic_scene(r, "r"), UsageError);
}

}  // namespace
}  // namespace tasc

namespace tasc {
namespace {

// The committed fixtures load, and (noise off) every mask pixel back-projects into its object's
// ground-truth box (pose + size from scene.json): the frames written to the file are right.
TEST(Fixtures, LoadAndMasksLieInTheirBoxes) {
  const std::filesystem::path root = std::filesystem::path(TASC_SOURCE_DIR) / "tests/data/synth";
  for (const char* id :
       {"banana-plate-top", "marker-mug-oblique", "hammer-peg-exact", "clutter-6"}) {
    const Scene s = load_scene(root / id);
    ASSERT_TRUE(s.truth) << id;
    EXPECT_EQ(s.masks.size(), s.truth->objects.size()) << id;
    EXPECT_FALSE(s.truth->required.empty()) << id;
    if (std::string(id) != "hammer-peg-exact") continue;
    for (const ObjectTruth& o : s.truth->objects) {
      const ObjectMask& m = mask_of(s, o.name);
      int n = 0;
      for (int v = 0; v < s.camera.height_px; ++v)
        for (int u = 0; u < s.camera.width_px; ++u) {
          if (!m.mask[static_cast<std::size_t>(v) * s.camera.width_px + u]) continue;
          const Eigen::Vector3d p_object =
              o.world_from_object.inverse() * back_project(s, u, v, s.depth.depth_m(u, v));
          EXPECT_TRUE((p_object.cwiseAbs().array() <= 0.5 * o.size_m.array() + 1e-3).all())
              << id << " " << o.name << " " << p_object.transpose();
          ++n;
        }
      EXPECT_GT(n, 0) << o.name;
    }
  }
}

}  // namespace
}  // namespace tasc
