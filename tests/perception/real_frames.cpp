// The real frames' annotations and the per-object acceptance check (real_frames.hpp).
#include "real_frames.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>

#include <spdlog/spdlog.h>

#include "tasc/perception/perception_internal.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace tasc::test {

fs::path captures_dir() {
  if (const char* env = std::getenv("TASC_REAL_CAPTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
}

bool captures_present() { return fs::exists(captures_dir() / "table_a-color.png"); }

Scene load_real_frame(const std::string& name) {
  const fs::path dir = captures_dir();
  return load_capture(dir / (name + "-color.png"), dir / (name + "-depth.png"),
                      dir / "camera_params.json");
}

const std::vector<Frame>& real_frames() {
  static const std::vector<Frame> frames = {
      {"table_a",
       {{"mustard bottle", 285, 110, {252, 42, 312, 158}},
        {"drill", 345, 150, {308, 92, 420, 218}},
        {"dark blue cup", 205, 190, {170, 143, 235, 236}},
        {"white mug", 295, 255, {266, 207, 348, 287}},
        {"cracker box", 490, 240, {412, 152, 588, 327}},
        {"meat can", 75, 310, {26, 262, 120, 350}},
        {"spice can", 175, 265, {152, 228, 195, 294}},
        {"teal bowl", 200, 350, {163, 306, 301, 434}},
        {"white bowl", 385, 345, {356, 316, 485, 430}},
        {"soup can", 540, 370, {498, 313, 580, 408}}},
       // The soup can's lid is a face of its own (cut from the cracker box's region at the
       // concave crease where they meet), so the can has its own node.
       {},
       {}},
      {"table_b",
       {{"wipes canister", 240, 130, {180, 20, 300, 220}},
        {"cashew can", 425, 175, {380, 125, 472, 232}},
        {"toy block", 245, 300, {210, 230, 282, 365}},
        {"purple cup", 468, 290, {420, 220, 518, 340}}},
       {},
       {}},
      // The drill's battery is a node of its own (the one spurious node allowed): LCCP cuts it
      // from the handle at a concave junction and its orange is not the black handle's colour.
      // The handle joins the body (join_attached_parts: most of its outline touches the body and
      // the battery).
      {"table_c",
       {{"cracker box", 262, 60, {202, 0, 325, 148}},
        {"mustard bottle", 195, 140, {148, 70, 234, 210}},
        {"soup can", 148, 185, {104, 132, 185, 236}, "meat can"},
        {"meat can", 155, 262, {103, 220, 200, 298}},
        {"teal bowl", 265, 195, {248, 160, 378, 266}},
        {"spice can", 310, 210, {292, 172, 330, 244}, "teal bowl"},
        {"drill", 375, 120, {334, 102, 432, 200}},
        {"dark blue mug", 480, 130, {423, 84, 516, 185}},
        {"white bowl", 412, 250, {402, 205, 535, 308}}},
       {},
       {}},
      {"table_d",
       {{"coffee bag", 125, 90, {70, 52, 198, 130}},
        {"small container", 245, 125, {202, 70, 286, 182}},
        {"long container", 445, 205, {340, 140, 552, 266}}},
       {},
       {}},
      // The green marker's body is a lying colour bar (kept under the minimum visible area); its
      // dark cap is a piece of its own, dropped.
      {"table_e",
       {{"wipes canister", 145, 130, {86, 42, 205, 192}},
        {"coffee bag", 85, 215, {30, 160, 135, 264}},
        {"black marker", 160, 215, {128, 188, 195, 243}},
        {"robot tin", 250, 130, {208, 78, 290, 188}, "small container"},
        {"eraser", 275, 197, {228, 168, 325, 222}, "small container"},
        {"small container", 290, 245, {218, 150, 335, 274}},
        {"purple cup (back)", 367, 172, {340, 138, 395, 212}},
        {"toy block", 418, 198, {398, 150, 442, 245}},
        {"long container", 510, 225, {420, 150, 605, 308}},
        {"green mug", 365, 300, {326, 252, 410, 348}},
        {"blue marker", 385, 278, {372, 262, 405, 310}, "green mug"},
        {"green marker", 590, 290, {558, 246, 622, 332}},
        {"purple cup (front)", 530, 380, {490, 333, 575, 438}}},
       {},
       {}},
  };
  return frames;
}

const Frame& real_frame(const std::string& name) {
  for (const Frame& f : real_frames())
    if (f.name == name) return f;
  throw std::out_of_range("no real frame " + name);
}

namespace {

// The node holding the annotated pixel: the most frequent node among the pixels within
// kAnnotationRadiusPx of it (depth dropouts leave holes inside objects); -1 when none.
constexpr int kAnnotationRadiusPx = 3;
constexpr std::size_t kMaxSpurious = 1;  // nodes holding no listed object (the acceptance)
int node_at(const std::vector<GroundedObject>& objects, int width_px, int u, int v) {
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

// Debug image of the segmentation before merges and filters (TASC_PERCEPTION_OVERLAY_DIR): each
// segment of the split (segment_regions, then split_colour_modes) in its own colour over the dimmed
// RGB, candidate pixels that may not seed a region darker, the chosen table's region tinted blue.
void write_stage_image(const Scene& scene, const GroundingOptions& options, const fs::path& path) {
  namespace pd = perception_detail;
  const GroundingOptions o = pd::pixel_options_for_camera(options, scene.camera);
  DepthToCloudOptions dc;
  dc.min_depth_m = o.min_depth_m;
  dc.max_depth_m = o.max_depth_m;
  dc.organized = true;
  dc.frame = CloudFrame::kCamera;
  const PointCloud cloud = depth_to_cloud(scene, dc);
  const auto plane = pd::find_support_plane(cloud, scene.camera, std::nullopt, {}, o);
  if (!plane) return;
  const double min_h = std::max(o.min_height_m, o.plane_noise_factor * plane->noise_m);
  const pd::CandidatePixels cand =
      pd::candidate_pixels(scene, cloud, pd::valid_pixels(cloud), *plane, min_h, o);
  const int black = pd::black_level(scene.rgb);  // once for both stages, as ground_objects
  std::vector<int> labels = pd::segment_regions(
      cloud, &scene.rgb, cand.candidate, cand.seedable,
      pd::enclosed_floors(cand.candidate, cloud, pd::valid_pixels(cloud), *plane, min_h, o), o,
      cand.lab, &scene.camera, black);
  pd::split_colour_modes(labels, scene.rgb, pd::TableGeometry(cloud, *plane, scene.camera), o,
                         nullptr, black);
  RgbImage img = scene.rgb;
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
  write_png_rgb(path, img);
}

bool listed_in(const std::vector<const char*>& names, const std::string& name) {
  return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
}

// A node holding no listed object is a cut object's remnant when at least half of its pixels lie
// on that object's remainder (a node across the border of a generous box is still mostly on it;
// one beside the box, a sliver between two objects or another object's part, is not).
constexpr double kRemnantShare = 0.5;

// The nodes holding no listed object that are cut objects' remnants, one node per cut object at
// most (as many as can be paired: a maximum matching, so the order of the nodes does not decide).
// Prints each such node's share on each cut object's remainder.
std::size_t remnant_nodes(const std::vector<CutObject>& cut,
                          const std::vector<GroundedObject>& objects, int width_px,
                          const std::vector<int>& spurious) {
  std::vector<std::vector<std::size_t>> on(spurious.size());  // node -> cut objects it lies on
  for (std::size_t i = 0; i < spurious.size(); ++i) {
    const GroundedObject& g = objects[static_cast<std::size_t>(spurious[i])];
    std::printf("  spurious %s px=%zu box=(%g %g %g %g)", g.label.c_str(), g.pixels.size(),
                g.box_px(0), g.box_px(1), g.box_px(2), g.box_px(3));
    for (std::size_t c = 0; c < cut.size(); ++c) {
      std::size_t n = 0;
      for (std::uint32_t px : g.pixels)
        n += cut[c].holds(static_cast<int>(px % static_cast<std::uint32_t>(width_px)),
                          static_cast<int>(px / static_cast<std::uint32_t>(width_px)))
                 ? 1
                 : 0;
      const double share = static_cast<double>(n) / static_cast<double>(g.pixels.size());
      std::printf(" on %s %.3f", cut[c].name, share);
      if (share >= kRemnantShare) on[i].push_back(c);
    }
    std::printf("\n");
  }
  // Augmenting paths (Kuhn): a handful of nodes and cut objects.
  std::vector<int> node_of_cut(cut.size(), -1);
  std::function<bool(std::size_t, std::vector<bool>&)> pair = [&](std::size_t i,
                                                                  std::vector<bool>& seen) {
    for (std::size_t c : on[i]) {
      if (seen[c]) continue;
      seen[c] = true;
      if (node_of_cut[c] < 0 || pair(static_cast<std::size_t>(node_of_cut[c]), seen)) {
        node_of_cut[c] = static_cast<int>(i);
        return true;
      }
    }
    return false;
  };
  std::size_t paired = 0;
  for (std::size_t i = 0; i < spurious.size(); ++i) {
    std::vector<bool> seen(cut.size(), false);
    paired += pair(i, seen) ? 1 : 0;
  }
  return paired;
}

}  // namespace

bool CutObject::holds(int u, int v) const {
  if (u < 0 || v < 0 || u >= width_px || v >= height_px) return false;
  // Inside the convex quadrilateral: on the same side of its four edges (either orientation: a
  // mirror reverses it).
  int sign = 0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const auto& a = corners[k];
    const auto& b = corners[(k + 1) % corners.size()];
    const long cross =
        static_cast<long>(b[0] - a[0]) * (v - a[1]) - static_cast<long>(b[1] - a[1]) * (u - a[0]);
    if (cross == 0) continue;
    const int s = cross > 0 ? 1 : -1;
    if (sign != 0 && s != sign) return false;
    sign = s;
  }
  return true;
}

void check_listed_objects(const Frame& f, int width_px,
                          const std::vector<GroundedObject>& objects) {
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
  std::vector<int> spurious_nodes;
  for (std::size_t k = 0; k < objects.size(); ++k)
    if (held.count(static_cast<int>(k)) == 0) spurious_nodes.push_back(static_cast<int>(k));
  const std::size_t remnants = remnant_nodes(f.cut, objects, width_px, spurious_nodes);
  const std::size_t spurious = spurious_nodes.size() - remnants;
  std::size_t lost = 0, shared = 0;
  for (const auto& [name, k] : node_of) lost += k < 0 ? 1 : 0;
  for (const auto& [k, names] : held) shared += names.size() - 1;
  std::printf(
      "%s: %zu nodes, %zu listed objects without a node, %zu sharing one, %zu spurious, %zu "
      "remnants of %zu cut objects\n",
      f.name.c_str(), objects.size(), lost, shared, spurious, remnants, f.cut.size());
  for (const auto& [k, names] : held)
    for (std::size_t i = 0; i < names.size(); ++i)
      for (std::size_t j = i + 1; j < names.size(); ++j)
        EXPECT_TRUE(stacked_pair(names[i], names[j]) || known_merged(names[i], names[j]))
            << f.name << ": " << names[i] << " and " << names[j] << " share "
            << objects[static_cast<std::size_t>(k)].label;
  // A cut object's remnant may be a node of its own (its annotated pixel may lie outside); any
  // other node holding no listed object is spurious, as on the capture.
  EXPECT_LE(spurious, kMaxSpurious + f.known_extra_spurious)
      << f.name << ": nodes holding no listed object (besides cut objects' remnants)";
  if (f.known_extra_spurious > 0) {
    EXPECT_GE(spurious, kMaxSpurious + f.known_extra_spurious)
        << f.name << ": spurious nodes fixed; update the frame";
  }
  // The node count per frame follows: at least one per listed object less the stacked or nested
  // ones and the known shortfalls, at most one more than listed.
  const auto stacked = static_cast<std::size_t>(std::count_if(
      f.objects.begin(), f.objects.end(), [](const Listed& o) { return o.on != nullptr; }));
  EXPECT_GE(objects.size() + stacked + f.known_lost.size() + f.known_merged.size(),
            f.objects.size())
      << f.name;
  EXPECT_LE(objects.size(), f.objects.size() + kMaxSpurious + f.known_extra_spurious + remnants)
      << f.name;
}

void ground_and_check(const Scene& scene, const Frame& f) {
  std::string name = f.name;  // file name of the overlays: "table_a", "table_a-mirror"
  std::replace(name.begin(), name.end(), '/', '-');
  // TASC_PERCEPTION_DEBUG=1 logs the plane candidates, the choice and the stage times.
  if (std::getenv("TASC_PERCEPTION_DEBUG")) spdlog::set_level(spdlog::level::debug);
  GroundingOptions options = capture_grounding_options();  // what build-graph uses for captures
  if (const char* o = std::getenv("TASC_PERCEPTION_OUTLIERS"))
    options.outlier_removal = *outlier_removal_from_string(o);
  const GroundingResult r = ground_objects(scene, options);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_TRUE(r.world_from_table);
  // Set TASC_PERCEPTION_OVERLAY_DIR to look at the clusters (docs/perception.md).
  if (const char* out = std::getenv("TASC_PERCEPTION_OVERLAY_DIR"); out && *out) {
    write_grounding_overlay(scene, r, fs::path(out) / ("perception-" + name + ".png"));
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
  constexpr double kMaxExtentM = 0.40;
  double longest_m = 0.0;
  for (const auto& g : r.objects) {
    EXPECT_GT(g.centre_world.z(), 0.0) << g.label;
    EXPECT_GT(g.extents_m.maxCoeff(), 0.015) << g.label;
    EXPECT_LT(g.extents_m.maxCoeff(), std::max(kMaxExtentM, f.known_oversized_m))
        << g.label;  // table_d: glossy table remnants widen one box
    longest_m = std::max(longest_m, g.extents_m.maxCoeff());
  }
  if (f.known_oversized_m > 0.0) {
    EXPECT_GT(longest_m, kMaxExtentM) << f.name << ": no node is oversized now; update the frame";
  }
}

}  // namespace tasc::test
