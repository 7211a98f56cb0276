// Cluttered placement (clutter.hpp), checked on the placed meshes with CGAL, independently of
// the 2-D hulls the placement uses: no vertex of one object inside another (ray parity), stacked
// and nested children resting on their parents (closest mesh distance), touching pairs really
// within millimetres, everything on the smaller table; and the option errors. (On a sloped
// inner surface the 0.5 mm vertical clearance is a smaller normal distance, so the lower bound
// is only "not touching into"; vertices inside are caught by the parity test.)
#include <gtest/gtest.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <filesystem>
#include <memory>

#include "tasc/core/error.hpp"
#include "tasc/synth/generate.hpp"

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Tri = Kernel::Triangle_3;
using Prim = CGAL::AABB_triangle_primitive<Kernel, std::vector<Tri>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Prim>>;

struct WorldMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Tri> triangles;
  std::unique_ptr<Tree> tree;
  explicit WorldMesh(const tasc::SceneObject& o) {
    const tasc::TriangleMesh m = o.object.mesh.transformed(o.world_from_object);
    vertices = m.vertices;
    for (const Eigen::Vector3i& t : m.triangles) {
      const auto p = [&](int k) {
        return Kernel::Point_3(m.vertices[t[k]].x(), m.vertices[t[k]].y(), m.vertices[t[k]].z());
      };
      triangles.emplace_back(p(0), p(1), p(2));
    }
    tree = std::make_unique<Tree>(triangles.begin(), triangles.end());
    tree->accelerate_distance_queries();
  }
  double distance(const Eigen::Vector3d& p) const {
    return std::sqrt(tree->squared_distance(Kernel::Point_3(p.x(), p.y(), p.z())));
  }
  // Ray parity along an oblique direction (no mesh edge or face is parallel to it).
  bool contains(const Eigen::Vector3d& p) const {
    const Kernel::Ray_3 ray(Kernel::Point_3(p.x(), p.y(), p.z()),
                            Kernel::Vector_3(0.3141, 0.2718, 0.9135));
    return tree->number_of_intersected_primitives(ray) % 2 == 1;
  }
};

std::vector<tasc::GeneratedScene> clutter_layouts() {
  std::vector<tasc::GeneratedScene> v;
  for (const tasc::ManifestScene& ms :
       tasc::read_synth_manifest(std::filesystem::path(TASC_SOURCE_DIR) / "datasets" /
                                 "clutter.json")
           .scenes) {
    tasc::SynthOptions o = ms.options;
    o.camera.width_px = 64;  // the layout does not depend on the image; keep rendering cheap
    o.camera.height_px = 48;
    v.push_back(tasc::generate_synthetic_scene(o, ms.id));
  }
  return v;
}

TEST(ClutterPlacement, NothingInterpenetratesChildrenRestTouchingPairsTouch) {
  const tasc::SynthManifest m = tasc::read_synth_manifest(std::filesystem::path(TASC_SOURCE_DIR) /
                                                          "datasets" / "clutter.json");
  const std::vector<tasc::GeneratedScene> scenes = clutter_layouts();
  std::size_t children = 0;
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    const auto& objs = scenes[k].objects;
    const std::string& id = m.scenes[k].id;
    std::vector<WorldMesh> meshes;
    for (const auto& o : objs) meshes.emplace_back(o);
    std::vector<std::vector<double>> gap(objs.size(), std::vector<double>(objs.size(), 1e9));
    for (std::size_t i = 0; i < objs.size(); ++i) {
      const tasc::TableOptions& t = m.scenes[k].options.table;
      for (const Eigen::Vector3d& p : meshes[i].vertices) {
        ASSERT_TRUE(p.x() > t.x_min_m && p.x() < t.x_max_m && p.y() > t.y_min_m &&
                    p.y() < t.y_max_m)
            << id << ": " << objs[i].name << " off the table";
        ASSERT_GE(p.z(), -1e-9) << id << ": " << objs[i].name << " below the table top";
      }
      for (std::size_t j = 0; j < objs.size(); ++j) {
        if (i == j) continue;
        std::size_t inside = 0;
        double closest = 1e9;
        for (const Eigen::Vector3d& p : meshes[i].vertices) {
          inside += meshes[j].contains(p) ? 1 : 0;
          closest = std::min(closest, meshes[j].distance(p));
        }
        EXPECT_EQ(inside, 0u) << id << ": " << objs[i].name << " inside " << objs[j].name;
        gap[std::min(i, j)][std::max(i, j)] =
            std::min(gap[std::min(i, j)][std::max(i, j)], closest);
      }
    }
    std::size_t close_pairs = 0;  // vertices of one within 3 mm of the other's mesh, either way
    for (std::size_t i = 0; i < objs.size(); ++i)
      for (std::size_t j = i + 1; j < objs.size(); ++j) close_pairs += gap[i][j] < 0.003 ? 1 : 0;
    EXPECT_GE(close_pairs, 3u) << id << ": touching pairs (vertices within 3 mm of another mesh)";
    // Children rest on their parents: their closest vertex is within clearance + 1 mm.
    const tasc::ClutterOptions& c = m.scenes[k].options.clutter;
    for (const auto* pairs : {&c.stacked, &c.nested})
      for (const tasc::ClutterPair& p : *pairs) {
        std::size_t ci = 0, pi = 0;
        for (std::size_t i = 0; i < objs.size(); ++i) {
          if (objs[i].name == p.child) ci = i;
          if (objs[i].name == p.parent) pi = i;
        }
        // Points every 1 mm along the child's triangle edges (faces meet faces: a box on a box
        // touches along edges, not at its corners).
        double closest = 1e9;
        const tasc::TriangleMesh child =
            objs[ci].object.mesh.transformed(objs[ci].world_from_object);
        for (const Eigen::Vector3i& t : child.triangles)
          for (int e = 0; e < 3; ++e) {
            const Eigen::Vector3d &a = child.vertices[t[e]], &b = child.vertices[t[(e + 1) % 3]];
            const int n = 1 + static_cast<int>((b - a).norm() / 0.001);
            for (int q = 0; q <= n; ++q)
              closest = std::min(closest, meshes[pi].distance(a + (b - a) * (double(q) / n)));
          }
        EXPECT_LE(closest, c.clearance_m + 0.001)
            << id << ": " << p.child << " floats above " << p.parent;
        EXPECT_GT(closest, 0.0) << id << ": " << p.child << " touches into " << p.parent;
        ++children;
      }
  }
  EXPECT_GE(children, 12u);
}

TEST(ClutterPlacement, InsertedObjectsStandAsTheirRelationSays) {
  // marker insert mug [[0, 2, 1]]: the marker's axis 0 (tip -> cap) points up, tip down.
  tasc::SynthOptions o;
  o.seed = 5;
  o.objects = {"mug", "marker", "can", "bowl"};
  o.layout = tasc::SynthLayout::clutter;
  o.clutter.nested = {{"marker", "mug"}, {"can", "bowl"}};
  o.camera.width_px = 64;
  o.camera.height_px = 48;
  const tasc::GeneratedScene g = tasc::generate_synthetic_scene(o, "insert");
  for (const auto& ob : g.objects) {
    const Eigen::Matrix3d R = ob.world_from_object.linear();
    if (ob.name == "marker") {
      EXPECT_NEAR(R.col(0).z(), 1.0, 1e-12);
    }
    if (ob.name == "can") {
      EXPECT_NEAR(R.col(2).z(), 1.0, 1e-12);
    }
  }
}

TEST(ClutterPlacement, BadPairsAndOptionsAreRefusedByName) {
  tasc::SynthOptions o;
  o.objects = {"mug", "marker", "box"};
  o.camera.width_px = 64;
  o.camera.height_px = 48;
  auto field_of = [&](tasc::SynthOptions opt) -> std::string {
    try {
      tasc::generate_synthetic_scene(opt, "bad");
    } catch (const tasc::UsageError& e) {
      return e.what();
    }
    return "";
  };
  tasc::SynthOptions a = o;
  a.clutter.nested = {{"marker", "mug"}};  // layout apart
  EXPECT_NE(field_of(a).find("--layout clutter"), std::string::npos);
  a.layout = tasc::SynthLayout::clutter;
  a.clutter.nested = {{"marker", "box"}};  // not hollow
  EXPECT_NE(field_of(a).find("not hollow"), std::string::npos);
  a.clutter.nested = {{"pen", "mug"}};
  EXPECT_NE(field_of(a).find("no object named 'pen'"), std::string::npos);
  a.clutter.nested = {{"marker", "mug"}};
  a.clutter.stacked = {{"marker", "box"}};
  EXPECT_NE(field_of(a).find("child of two pairs"), std::string::npos);
  a.clutter.stacked = {{"mug", "box"}};  // mug holds the marker and stands on the box
  EXPECT_NE(field_of(a).find("pairs do not chain"), std::string::npos);
  tasc::SynthOptions b = o;
  b.table.x_min_m = 2.0;  // beyond x_max
  EXPECT_NE(field_of(b).find("--table"), std::string::npos);
  b = o;
  b.layout = tasc::SynthLayout::clutter;
  b.clutter.touching = 1.5;
  EXPECT_NE(field_of(b).find("--touching"), std::string::npos);
}

TEST(ClutterPlacement, DefaultArgumentsUnchangedNewOnesRecorded) {
  tasc::SynthOptions o;
  o.seed = 3;
  o.task = "banana-plate";
  EXPECT_EQ(tasc::synth_arguments(o),
            "--seed 3 --task banana-plate --camera top --width 640 --height 480");
  o.layout = tasc::SynthLayout::clutter;
  o.clutter.touching = 0.5;
  o.clutter.nested = {{"marker", "mug"}};
  o.table.x_min_m = 0.2;
  o.table.floor = tasc::FloorLook::carpet;
  EXPECT_EQ(tasc::synth_arguments(o),
            "--seed 3 --task banana-plate --camera top --width 640 --height 480"
            " --table 0.2,1.25,-0.75,0.75 --floor carpet --layout clutter --touching 0.5"
            " --nest marker/mug");
}

}  // namespace
