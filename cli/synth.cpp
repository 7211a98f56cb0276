// tasc synth: generate one synthetic scene folder, or every scene of a dataset manifest.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "cli/command.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/synth/generate.hpp"

namespace tasc::cli {

namespace {

struct SynthArgs {
  std::string out, task, objects, camera = "top", manifest, seed_text = "0";
  int n_objects = 0, width = 640, height = 480;
  bool no_noise = false, overwrite = false;
  unsigned threads = 0;
  std::string layout = "apart", table, floor = "plain";
  double touching = 0.0, table_thickness_m = 0.0,
         floor_below_m = TableOptions{}.floor_below_table_m;
  std::vector<std::string> stack, nest;
};

// "child/parent" -> the pair (--stack / --nest).
ClutterPair parse_pair(const std::string& text, const char* flag) {
  const auto slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size() ||
      text.find('/', slash + 1) != std::string::npos)
    throw UsageError(flag,
                     "expected child/parent object names (e.g. marker/mug), got '" + text + "'");
  return {text.substr(0, slash), text.substr(slash + 1)};
}

// "--table x_min,x_max,y_min,y_max" (metres).
void parse_table_extent(const std::string& text, TableOptions& t) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    double x = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), x);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size())
      throw UsageError("--table", "expected x_min,x_max,y_min,y_max in metres, got '" + text + "'");
    v.push_back(x);
  }
  if (v.size() != 4)
    throw UsageError("--table", "expected x_min,x_max,y_min,y_max in metres, got '" + text + "'");
  t.x_min_m = v[0];
  t.x_max_m = v[1];
  t.y_min_m = v[2];
  t.y_max_m = v[3];
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty()) throw UsageError("--objects", "empty category name in '" + text + "'");
    items.push_back(item);
  }
  return items;
}

// Strict: digits only (CLI11 would wrap "-1" into a huge unsigned value).
std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw UsageError("--seed", "expected an integer in [0, 2^64 - 1], got '" + text + "'");
  return v;
}

std::string folder_name(const std::filesystem::path& p) {
  const std::filesystem::path n = p.lexically_normal();
  return n.has_filename() ? n.filename().string() : n.parent_path().filename().string();
}

void write_generated(const GeneratedScene& g, const std::filesystem::path& folder, bool overwrite) {
  WriteSceneOptions wo;
  wo.overwrite = overwrite;
  wo.write_labels = true;
  write_scene(g.scene, folder, wo);
}

void run_single(const SynthArgs& a, const std::vector<std::string>& given) {
  SynthOptions o;
  o.seed = parse_seed(a.seed_text);
  o.task = a.task;
  if (!a.objects.empty()) o.objects = split_list(a.objects);
  o.n_objects = a.n_objects;
  if (std::count(given.begin(), given.end(), "--n-objects") && a.n_objects == 0)
    throw UsageError("--n-objects", "expected a count in [2, 13], got 0");
  o.camera.view = a.camera;
  o.camera.width_px = a.width;
  o.camera.height_px = a.height;
  o.noise.enabled = !a.no_noise;
  o.threads = a.threads;
  if (!a.table.empty()) parse_table_extent(a.table, o.table);
  o.table.thickness_m = a.table_thickness_m;
  o.table.floor_below_table_m = a.floor_below_m;
  o.table.floor = floor_look_from_string(a.floor, "--floor");
  o.layout = synth_layout_from_string(a.layout, "--layout");
  o.clutter.touching = a.touching;
  for (const std::string& p : a.stack) o.clutter.stacked.push_back(parse_pair(p, "--stack"));
  for (const std::string& p : a.nest) o.clutter.nested.push_back(parse_pair(p, "--nest"));
  const auto t0 = std::chrono::steady_clock::now();
  const GeneratedScene g = generate_synthetic_scene(o, folder_name(a.out));
  write_generated(g, a.out, a.overwrite);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info("synth: wrote {} ({} objects, {} relations) in {:.2f} s", a.out,
               g.scene.truth->objects.size(), g.scene.truth->relations.size(), s);
}

void run_manifest(const SynthArgs& a, const std::vector<std::string>& given) {
  for (const char* flag :
       {"--seed", "--task", "--objects", "--n-objects", "--camera", "--width", "--height",
        "--no-noise", "--table", "--table-thickness", "--floor-below", "--floor", "--layout",
        "--touching", "--stack", "--nest"})
    if (std::count(given.begin(), given.end(), flag))
      throw UsageError(flag, "not allowed with --manifest (the manifest sets it per scene)");
  const SynthManifest m = read_synth_manifest(a.manifest);
  const std::filesystem::path root = a.out;
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::size_t> done{0};
  std::mutex log_mutex;
  // Scenes in parallel, each rendered on one thread: the files do not depend on the thread count.
  parallel_for(m.scenes.size(), a.threads, [&](std::size_t i) {
    SynthOptions o = m.scenes[i].options;
    o.threads = 1;
    GeneratedScene g;
    try {
      g = generate_synthetic_scene(o, m.scenes[i].id);
    } catch (const InputError& e) {  // e.g. objects that do not fit: say which scene
      throw InputError(a.manifest, "/scenes/" + std::to_string(i) + " (" + m.scenes[i].id + ")",
                       e.what());
    }
    g.scene.generator["manifest"] = m.name;
    write_generated(g, root / m.scenes[i].id, a.overwrite);
    const std::size_t k = ++done;
    std::lock_guard<std::mutex> lock(log_mutex);
    spdlog::info("synth: [{}/{}] {} {}", k, m.scenes.size(), m.name, m.scenes[i].id);
  });
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info("synth: manifest '{}': {} scenes in {:.1f} s ({} threads) under {}", m.name,
               m.scenes.size(), s, resolve_thread_count(a.threads), root.string());
}

}  // namespace

void add_synth_command(CLI::App& sub) {
  auto a = std::make_shared<SynthArgs>();
  sub.add_option("--out", a->out,
                 "Output scene folder (with --manifest: the folder that receives one "
                 "sub-folder per scene)")
      ->required();
  sub.add_option("--seed", a->seed_text,
                 "Seed of every random choice (objects, sizes, placement, noise), 0..2^64-1")
      ->capture_default_str();
  auto* task = sub.add_option("--task", a->task,
                              "Paper task: banana-plate, marker-mug or hammer-peg (places the "
                              "six simulation objects, requires the task's relation)");
  auto* objects = sub.add_option("--objects", a->objects,
                                 "Comma-separated categories, e.g. mug,marker,can,can");
  auto* n_objects =
      sub.add_option("--n-objects", a->n_objects,
                     "Number of distinct categories picked by the seed (2..13, with at least one "
                     "actor-target pair)");
  auto* manifest = sub.add_option("--manifest", a->manifest,
                                  "Dataset manifest (datasets/<name>.json): generate "
                                  "all its scenes under --out");
  task->excludes(objects)->excludes(n_objects)->excludes(manifest);
  objects->excludes(n_objects)->excludes(manifest);
  n_objects->excludes(manifest);
  sub.add_option("--camera", a->camera,
                 "Camera: top (1.0 m above the table centre) or oblique (45 degrees, "
                 "from the front)")
      ->capture_default_str();
  sub.add_option("--width", a->width, "Image width in pixels")->capture_default_str();
  sub.add_option("--height", a->height, "Image height in pixels")->capture_default_str();
  sub.add_flag("--no-noise", a->no_noise,
               "Exact depth (no sensor noise, dropouts or holes; still quantised)");
  sub.add_option("--table", a->table,
                 "Table top extent x_min,x_max,y_min,y_max in metres (world; default "
                 "-0.25,1.25,-0.75,0.75: fills every view)");
  sub.add_option("--table-thickness", a->table_thickness_m,
                 "Table slab thickness in metres (0: only the top "
                 "plane; > 0: its sides are rendered)")
      ->capture_default_str();
  sub.add_option("--floor-below", a->floor_below_m,
                 "Floor plane this far below the table top, metres")
      ->capture_default_str();
  sub.add_option("--floor", a->floor, "Floor look: plain (grey) or carpet (textured)")
      ->capture_default_str();
  sub.add_option("--layout", a->layout,
                 "apart (footprints >= 2 cm apart) or clutter (touching, stacked and "
                 "nested objects, kept on the table)")
      ->capture_default_str();
  sub.add_option("--touching", a->touching,
                 "clutter: probability that an object is placed touching another")
      ->capture_default_str();
  sub.add_option("--stack", a->stack,
                 "clutter: child/parent, the child resting on the parent (e.g. can_2/can_1); "
                 "repeatable");
  sub.add_option("--nest", a->nest,
                 "clutter: child/parent, the child inside a hollow parent (mug, cup, bowl, plate; "
                 "e.g. marker/mug); repeatable");
  sub.add_flag("--overwrite", a->overwrite, "Replace existing non-empty scene folders");
  sub.add_option("--threads", a->threads,
                 "Worker threads (0 = all cores); outputs do not depend on it")
      ->capture_default_str();
  sub.callback([a, &sub] {
    std::vector<std::string> given;
    for (const CLI::Option* opt : sub.get_options())
      if (opt->count() > 0) given.push_back(opt->get_name());
    if (!a->manifest.empty()) {
      run_manifest(*a, given);
      return;
    }
    if (a->task.empty() && a->objects.empty() &&
        !std::count(given.begin(), given.end(), "--n-objects"))
      throw UsageError("--task/--objects/--n-objects/--manifest", "give one of them");
    run_single(*a, given);
  });
}

}  // namespace tasc::cli
