// grounding_digest: a full-precision dump of what geometric grounding outputs, to prove that a
// speed change leaves it unchanged (issue 15). Run it before and after a change and diff:
//
//   build/bench/grounding_digest > before.txt   # ... change, rebuild ...
//   build/bench/grounding_digest > after.txt && python3 bench/compare_digests.py before.txt
//   after.txt
//
// Sets: the real captures table_a..table_e (watershed-lccp, as build-graph runs captures; read
// from $TASC_REAL_CAPTURES or <source>/../shared/real-captures, skipped when absent), the
// synthetic clutter set (datasets/clutter.json, both object splits), the robustness and
// sim-tasks sets (depth split, as build-graph runs scene folders), and the synthetic frames that
// bench_perception times. Per scene: the support plane,
// the height threshold and the object count, a hash of the label image (object index per pixel);
// per object: pixel count, a hash of its points, centre, axes and extents printed with 17
// significant digits (bit-exact). Argument: set names to run (default: all).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "tasc/perception/grounding.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/synth/generate.hpp"

namespace {

namespace fs = std::filesystem;

// FNV-1a over raw bytes.
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
};

void print_vector(const char* name, const double* v, int n) {
  std::printf(" %s", name);
  for (int k = 0; k < n; ++k) std::printf(" %.17g", v[k]);
}

void digest(const std::string& set, const tasc::Scene& scene, const tasc::GroundingOptions& o) {
  const tasc::GroundingResult r = tasc::ground_objects(scene, o);
  const std::size_t n_px = static_cast<std::size_t>(scene.depth.width_px) *
                           static_cast<std::size_t>(scene.depth.height_px);
  std::vector<std::uint16_t> label(n_px, 0);
  for (std::size_t k = 0; k < r.objects.size(); ++k)
    for (std::uint32_t px : r.objects[k].pixels) label[px] = static_cast<std::uint16_t>(k + 1);
  Fnv lh;
  lh.add(label.data(), label.size() * sizeof(std::uint16_t));
  std::printf("%s %s %s objects %zu labels %016llx min_height %.17g", set.c_str(), scene.id.c_str(),
              tasc::to_string(o.object_split), r.objects.size(),
              static_cast<unsigned long long>(lh.h), r.min_height_used_m);
  if (r.table) {
    print_vector("table_normal", r.table->normal_world.data(), 3);
    std::printf(" table_height %.17g table_inliers %zu", r.table->height_m, r.table->inliers);
  }
  print_vector("world_from_cam", r.world_from_cam.matrix().data(), 12);
  std::printf("\n");
  for (const tasc::PlaneCandidate& c : r.plane_candidates) {
    std::printf("  plane");
    print_vector("n_cam", c.n_cam.data(), 3);
    std::printf(" d %.17g region %zu supported %zu chosen %d same %d\n", c.d_m, c.region_px,
                c.supported_px, c.chosen ? 1 : 0, c.same_surface_as_larger ? 1 : 0);
  }
  for (const tasc::GroundedObject& g : r.objects) {
    Fnv ph;
    ph.add(g.points_world.data(), static_cast<std::size_t>(g.points_world.size()) * sizeof(double));
    std::printf("  %s pixels %zu points %016llx", g.label.c_str(), g.pixels.size(),
                static_cast<unsigned long long>(ph.h));
    print_vector("centre", g.centre_world.data(), 3);
    print_vector("axes", g.axes_world.data(), 9);
    print_vector("extents", g.extents_m.data(), 3);
    print_vector("box_px", g.box_px.data(), 4);
    std::printf("\n");
  }
  std::fflush(stdout);
}

void digest_manifest(const std::string& set, const std::vector<tasc::ObjectSplit>& splits) {
  const tasc::SynthManifest m =
      tasc::read_synth_manifest(fs::path(TASC_SOURCE_DIR) / "datasets" / (set + ".json"));
  for (const tasc::ManifestScene& ms : m.scenes) {
    tasc::SynthOptions so = ms.options;
    so.threads = 0;  // rendering only; the images do not depend on it
    const tasc::Scene scene = tasc::generate_synthetic_scene(so, ms.id).scene;
    for (tasc::ObjectSplit split : splits) {
      tasc::GroundingOptions o;
      o.segmentation = tasc::Segmentation::kGeometric;
      o.object_split = split;
      digest(set, scene, o);
    }
  }
}

void digest_real() {
  const char* env = std::getenv("TASC_REAL_CAPTURES");
  const fs::path dir =
      env ? fs::path(env) : fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
  for (const char* name : {"table_a", "table_b", "table_c", "table_d", "table_e"}) {
    const std::string n(name);
    if (!fs::exists(dir / (n + "-color.png"))) {
      std::fprintf(stderr, "grounding_digest: no real capture %s in %s: skipped\n", name,
                   dir.string().c_str());
      continue;
    }
    const tasc::Scene scene = tasc::load_capture(dir / (n + "-color.png"), dir / (n + "-depth.png"),
                                                 dir / "camera_params.json");
    digest("real", scene, tasc::capture_grounding_options());  // what build-graph runs on captures
  }
}

// The synthetic frames bench_perception times (seed 7, ten objects).
void digest_bench_frames() {
  for (const auto& [view, w, h] : {std::tuple{"top", 640, 480}, std::tuple{"oblique", 640, 480},
                                   std::tuple{"top", 1280, 720}}) {
    tasc::SynthOptions so;
    so.seed = 7;
    so.n_objects = 10;
    so.camera.view = view;
    so.camera.width_px = w;
    so.camera.height_px = h;
    so.threads = 0;
    tasc::Scene scene = tasc::generate_synthetic_scene(so, "bench").scene;
    scene.id = std::string(view) + "_" + std::to_string(w) + "x" + std::to_string(h);
    digest("bench", scene, {});
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> sets;
  for (int k = 1; k < argc; ++k) sets.insert(argv[k]);
  auto wanted = [&](const char* s) { return sets.empty() || sets.count(s) > 0; };
  if (wanted("bench")) digest_bench_frames();
  if (wanted("real")) digest_real();
  if (wanted("clutter"))
    digest_manifest("clutter", {tasc::ObjectSplit::kDepth, tasc::ObjectSplit::kWatershedLccp});
  if (wanted("robustness")) digest_manifest("robustness", {tasc::ObjectSplit::kDepth});
  if (wanted("sim-tasks")) digest_manifest("sim-tasks", {tasc::ObjectSplit::kDepth});
  return 0;
}
