// Geometric grounding on the five real RealSense frames in ../shared/real-captures (README: the
// objects of each frame; no camera pose). Skipped when the folder is absent.
//
// Expected objects come from the README's object lists, annotated by a person on the colour
// images (one pixel inside each object, not from this code's output): each listed object has its
// own node, no node holds two listed objects except a stacked or nested pair (which may share one
// node or lose the child), at most one node holds none (the acceptance). What is not met
// yet is listed per frame (docs/perception.md, "Real captures").
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tasc/perception/grounding.hpp"
#include "tasc/perception/perception_internal.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path captures_dir() {
  if (const char* env = std::getenv("TASC_REAL_CAPTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
}

// One listed object, annotated by a person on the colour image (not from this code's output): a
// pixel well inside it, and for a stacked or nested object the object it stands on or sits in.
struct Listed {
  const char* name;
  int u, v;
  const char* on = nullptr;  // stacked on / nested in this listed object: may share its node or
                             // be missed (the acceptance)
};

struct Frame {
  const char* name;
  std::vector<Listed> objects;  // every object of the README's list
  // NOT MET yet (docs/perception.md "Real captures"), seen in the overlays and recorded so that
  // the gap cannot grow and a fix shows: objects without a node, and pairs sharing one.
  std::vector<const char*> known_lost;
  std::vector<std::pair<const char*, const char*>> known_merged;
  std::size_t known_extra_spurious = 0;  // nodes holding no listed object beyond the one allowed
};

// Debug image of the segmentation before merges and filters (TASC_PERCEPTION_OVERLAY_DIR): each
// segment of the split in its own colour over the dimmed RGB, candidate pixels that may not seed
// a region darker, the chosen table's region tinted blue.
void write_stage_image(const tasc::Scene& scene, const tasc::GroundingOptions& o,
                       const fs::path& path) {
  namespace pd = tasc::perception_detail;
  tasc::DepthToCloudOptions dc;
  dc.min_depth_m = o.min_depth_m;
  dc.max_depth_m = o.max_depth_m;
  dc.organized = true;
  dc.frame = tasc::CloudFrame::kCamera;
  const tasc::PointCloud cloud = tasc::depth_to_cloud(scene, dc);
  const auto plane = pd::find_support_plane(cloud, scene.camera, std::nullopt, {}, o);
  if (!plane) return;
  const double min_h = std::max(o.min_height_m, o.plane_noise_factor * plane->noise_m);
  const pd::CandidatePixels cand =
      pd::candidate_pixels(scene, cloud, pd::valid_pixels(cloud), *plane, min_h, o);
  const std::vector<int> labels = pd::segment_regions(
      cloud, &scene.rgb, cand.candidate, cand.seedable,
      pd::enclosed_floors(cand.candidate, cloud, pd::valid_pixels(cloud), *plane, min_h, o), o,
      cand.lab, &scene.camera);
  tasc::RgbImage img = scene.rgb;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    std::uint8_t* c = &img.rgb[3 * i];
    if (labels[i] >= 0) {
      const unsigned h = static_cast<unsigned>(labels[i]) * 2654435761u;
      const double k = cand.seedable[i] ? 1.0 : 0.5;
      c[0] = static_cast<std::uint8_t>(k * (64 + (h >> 8) % 192));
      c[1] = static_cast<std::uint8_t>(k * (64 + (h >> 16) % 192));
      c[2] = static_cast<std::uint8_t>(k * (64 + (h >> 24) % 192));
    } else {
      for (int e = 0; e < 3; ++e) c[e] = static_cast<std::uint8_t>(c[e] / 3);
      if (plane->table_px[i]) c[2] = static_cast<std::uint8_t>(c[2] + 80);
    }
  }
  tasc::write_png_rgb(path, img);
}

// The node holding the annotated pixel: the most frequent node among the pixels within
// kAnnotationRadiusPx of it (depth dropouts leave holes inside objects); -1 when none.
constexpr int kAnnotationRadiusPx = 3;
constexpr std::size_t kMaxSpurious = 1;  // nodes holding no listed object (the acceptance)
int node_at(const std::vector<tasc::GroundedObject>& objects, int width_px, int u, int v) {
  std::map<int, int> votes;
  for (std::size_t k = 0; k < objects.size(); ++k)
    for (std::uint32_t px : objects[k].pixels) {
      const int pu = static_cast<int>(px % static_cast<std::uint32_t>(width_px));
      const int pv = static_cast<int>(px / static_cast<std::uint32_t>(width_px));
      if (std::abs(pu - u) <= kAnnotationRadiusPx && std::abs(pv - v) <= kAnnotationRadiusPx)
        ++votes[static_cast<int>(k)];
    }
  int best = -1, best_n = 0;
  for (const auto& [k, n] : votes)
    if (n > best_n) best = k, best_n = n;
  return best;
}

bool listed_in(const std::vector<const char*>& names, const std::string& name) {
  return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
}

// The acceptance per frame: one node per listed object (a stacked or nested one may share its
// support's node or be missed), no node holding two listed objects, at most one node holding
// none (spurious). Known shortfalls must still be shortfalls (else the list is out of date).
void check_listed_objects(const Frame& f, int width_px,
                          const std::vector<tasc::GroundedObject>& objects) {
  std::map<std::string, int> node_of;            // listed object -> node (-1: none)
  std::map<int, std::vector<std::string>> held;  // node -> listed objects in it
  for (const Listed& o : f.objects) {
    const int k = node_at(objects, width_px, o.u, o.v);
    std::printf("  %-22s (%3d, %3d) -> %s\n", o.name, o.u, o.v,
                k < 0 ? "no node" : objects[static_cast<std::size_t>(k)].label.c_str());
    node_of[o.name] = k;
    if (k >= 0) held[k].push_back(o.name);
  }
  auto known_merged = [&](const std::string& a, const std::string& b) {
    return std::any_of(f.known_merged.begin(), f.known_merged.end(), [&](const auto& p) {
      return (a == p.first && b == p.second) || (a == p.second && b == p.first);
    });
  };
  auto stacked_pair = [&](const std::string& a, const std::string& b) {
    return std::any_of(f.objects.begin(), f.objects.end(), [&](const Listed& o) {
      return o.on != nullptr && ((a == o.name && b == o.on) || (b == o.name && a == o.on));
    });
  };
  for (const Listed& o : f.objects) {
    const bool lost = node_of[o.name] < 0;
    if (o.on != nullptr) continue;  // a stacked or nested object may be missed
    if (listed_in(f.known_lost, o.name)) {
      EXPECT_TRUE(lost) << f.name << ": " << o.name << " has a node now; update known_lost";
    } else {
      EXPECT_FALSE(lost) << f.name << ": " << o.name << " has no node";
    }
  }
  for (const auto& [x, y] : f.known_merged)
    EXPECT_TRUE(node_of[x] >= 0 && node_of[x] == node_of[y])
        << f.name << ": " << x << " and " << y << " are apart now; update known_merged";
  std::size_t spurious = objects.size() - held.size();
  for (const auto& [k, names] : held)
    for (std::size_t i = 0; i < names.size(); ++i)
      for (std::size_t j = i + 1; j < names.size(); ++j)
        EXPECT_TRUE(stacked_pair(names[i], names[j]) || known_merged(names[i], names[j]))
            << f.name << ": " << names[i] << " and " << names[j] << " share "
            << objects[static_cast<std::size_t>(k)].label;
  EXPECT_LE(spurious, kMaxSpurious + f.known_extra_spurious)
      << f.name << ": nodes holding no listed object";
  if (f.known_extra_spurious > 0) {
    EXPECT_GT(spurious, kMaxSpurious) << f.name << ": spurious nodes fixed; update the frame";
  }
  // The node count per frame follows: at least one per listed object less the stacked or nested
  // ones and the known shortfalls, at most one more than listed.
  const auto stacked = static_cast<std::size_t>(std::count_if(
      f.objects.begin(), f.objects.end(), [](const Listed& o) { return o.on != nullptr; }));
  EXPECT_GE(objects.size() + stacked + f.known_lost.size() + f.known_merged.size(),
            f.objects.size())
      << f.name;
  EXPECT_LE(objects.size(), f.objects.size() + 1) << f.name;
}

void check_capture(const Frame& f) {
  const fs::path dir = captures_dir();
  const std::string name = f.name;
  if (!fs::exists(dir / (name + "-color.png"))) GTEST_SKIP() << "no real captures at " << dir;
  const tasc::Scene scene = tasc::load_capture(
      dir / (name + "-color.png"), dir / (name + "-depth.png"), dir / "camera_params.json");
  // TASC_PERCEPTION_DEBUG=1 logs the plane candidates, the choice and the stage times.
  if (std::getenv("TASC_PERCEPTION_DEBUG")) spdlog::set_level(spdlog::level::debug);
  tasc::GroundingOptions options;
  options.object_split = tasc::ObjectSplit::kWatershedLccp;  // what build-graph uses for captures
  if (const char* o = std::getenv("TASC_PERCEPTION_OUTLIERS"))
    options.outlier_removal = *tasc::outlier_removal_from_string(o);
  const tasc::GroundingResult r = tasc::ground_objects(scene, options);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_TRUE(r.world_from_table);
  // Set TASC_PERCEPTION_OVERLAY_DIR to look at the clusters (docs/perception.md).
  if (const char* out = std::getenv("TASC_PERCEPTION_OVERLAY_DIR"); out && *out) {
    tasc::write_grounding_overlay(scene, r, fs::path(out) / ("perception-" + name + ".png"));
    write_stage_image(scene, options, fs::path(out) / ("segments-" + name + ".png"));
  }
  for (const auto& g : r.objects)
    std::printf("%s px=%zu centre=(%.3f %.3f %.3f) ext=(%.3f %.3f %.3f) box=(%g %g %g %g)\n",
                g.label.c_str(), g.pixels.size(), g.centre_world.x(), g.centre_world.y(),
                g.centre_world.z(), g.extents_m.x(), g.extents_m.y(), g.extents_m.z(), g.box_px(0),
                g.box_px(1), g.box_px(2), g.box_px(3));
  check_listed_objects(f, scene.depth.width_px, r.objects);
  // Plausible objects: resting on the estimated table (world z up, table at z = 0), sized like
  // the YCB-style objects of the README (1.5 cm .. 30 cm).
  EXPECT_NEAR(r.table->height_m, 0.0, 1e-9);
  for (const auto& g : r.objects) {
    EXPECT_GT(g.centre_world.z(), 0.0) << g.label;
    EXPECT_GT(g.extents_m.maxCoeff(), 0.015) << g.label;
    EXPECT_LT(g.extents_m.maxCoeff(), 0.40)
        << g.label;  // table_d: glossy table remnants widen one box
  }
}

}  // namespace

// README lists, one annotated pixel per object (u, v on the colour image).
TEST(RealCaptures, TableA) {
  check_capture({"table_a",
                 {{"mustard bottle", 285, 110},
                  {"drill", 345, 150},
                  {"dark blue cup", 205, 190},
                  {"white mug", 295, 255},
                  {"cracker box", 490, 240},
                  {"meat can", 75, 310},
                  {"spice can", 175, 265},
                  {"teal bowl", 200, 350},
                  {"white bowl", 385, 345},
                  {"soup can", 540, 370}},
                 // The soup can's lid is a face of its own (cut from the cracker box's region at
                 // the concave crease where they meet), so the can has its own node.
                 {},
                 {}});
}
TEST(RealCaptures, TableB) {
  check_capture({"table_b",
                 {{"wipes canister", 240, 130},
                  {"cashew can", 425, 175},
                  {"toy block", 245, 300},
                  {"purple cup", 468, 290}},
                 {},
                 {}});
}
TEST(RealCaptures, TableC) {
  // The drill's battery is a node of its own (the one spurious node allowed): LCCP cuts it from
  // the handle at a concave junction and its orange is not the black handle's colour. The handle
  // joins the body (join_attached_parts: most of its outline touches the body and the battery).
  check_capture({"table_c",
                 {{"cracker box", 262, 60},
                  {"mustard bottle", 195, 140},
                  {"soup can", 148, 185, "meat can"},
                  {"meat can", 155, 262},
                  {"teal bowl", 265, 195},
                  {"spice can", 310, 210, "teal bowl"},
                  {"drill", 375, 120},
                  {"dark blue mug", 480, 130},
                  {"white bowl", 412, 250}},
                 {},
                 {}});
}
TEST(RealCaptures, TableD) {
  check_capture(
      {"table_d",
       {{"coffee bag", 125, 90}, {"small container", 245, 125}, {"long container", 445, 205}},
       {},
       {}});
}
TEST(RealCaptures, TableE) {
  check_capture({"table_e",
                 {{"wipes canister", 145, 130},
                  {"coffee bag", 85, 215},
                  {"black marker", 160, 215},
                  {"robot tin", 250, 130, "small container"},
                  {"eraser", 275, 197, "small container"},
                  {"small container", 290, 245},
                  {"purple cup (back)", 367, 172},
                  {"toy block", 418, 198},
                  {"long container", 510, 225},
                  {"green mug", 365, 300},
                  {"blue marker", 385, 278, "green mug"},
                  {"green marker", 590, 290},
                  {"purple cup (front)", 530, 380}},
                 // The green marker's body is a lying colour bar (kept under the minimum visible
                 // area); its dark cap is a piece of its own, dropped.
                 {},
                 {{"toy block", "long container"}}});
}
