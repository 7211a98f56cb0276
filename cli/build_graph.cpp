// `tasc build-graph`: the interaction graph of one scene, a capture, or every scene of a dataset,
// with the relation metrics when ground truth is present (relations.csv).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "cli/command.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/core/heap_policy.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/core/version.hpp"
#include "tasc/graph/graph_builder.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/sim/replay.hpp"

namespace fs = std::filesystem;

namespace tasc::cli {

namespace {

struct BuildGraphArgs {
  std::vector<std::string> scenes;
  std::string dataset;
  std::string capture_rgb, capture_depth, intrinsics;
  std::string out;
  std::string vlm = "recorded";
  std::string segmentation = "auto";  // flags as given; parsed below (auto = nullopt)
  std::string axes = "pca";
  std::string object_split = "auto";
  std::optional<Segmentation> segmentation_choice;
  ObjectAxes axes_choice = ObjectAxes::kPca;
  std::optional<ObjectSplit> object_split_choice;
  bool capture = false;  // set for --capture-rgb runs
  std::string prompts;
  std::string shard;               // --dataset: "i/n" or "auto" (Slurm array task)
  std::vector<std::string> merge;  // relations.csv files of shards
  unsigned threads = 0;
  bool ply = false;
  bool overwrite = false;
  std::uint64_t seed = 0;
  OpenAiOptions openai = openai_options_from_environment();
  OracleErrors oracle;
  double aff_tolerance_rad = RelationMetricOptions{}.aff_tolerance_rad;
};

struct SceneOutcome {
  std::string id;
  std::optional<RelationScore> score;
  std::size_t nodes = 0, edges = 0;
};

// A closed-set flag: "auto" (when allowed) -> nullopt, else the library's from-string parser.
template <class E>
std::optional<E> parse_choice(const char* flag, const std::string& value,
                              std::optional<E> (*from_string)(std::string_view),
                              const std::string& allowed, bool auto_allowed) {
  if (auto_allowed && value == "auto") return std::nullopt;
  if (const std::optional<E> e = from_string(value)) return e;
  throw UsageError(flag, "unknown value '" + value + "' (expected " + allowed + ")");
}

// labels.png: the instance segmentation the nodes were grounded from, 16-bit, id = the node's
// label_id (graph.json "labels" is the id -> node table, as scene.json's), 0 = no node.
void write_labels_png(const Scene& scene, const GraphBuildResult& r, const fs::path& path) {
  const int w = scene.depth.width_px, h = scene.depth.height_px;
  std::vector<std::uint16_t> ids(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  for (std::size_t n = 0; n < r.graph.nodes.size(); ++n)
    for (std::uint32_t px : r.grounding.objects[r.grounded_index[n]].pixels)
      ids[px] = static_cast<std::uint16_t>(r.graph.nodes[n].label_id);
  write_png_gray16(path, w, h, ids);
}

// run.json: how the grounding went: the support plane candidates with their evidence, the height
// threshold used, and wall-clock times per stage (the only content that differs between runs).
void write_run_json(const GraphBuildResult& r, double build_s, double outputs_s,
                    const fs::path& path) {
  OrderedJson run;
  run["tool"] = std::string("tasc ") + version() + " (git " + git_revision() + ")";
  OrderedJson planes = OrderedJson::array();
  for (const PlaneCandidate& c : r.grounding.plane_candidates) {
    OrderedJson p;
    p["normal_cam"] = OrderedJson::array({c.n_cam.x(), c.n_cam.y(), c.n_cam.z()});
    p["distance_m"] = c.d_m;
    p["region_px"] = c.region_px;
    p["supported_px"] = c.supported_px;
    p["same_surface_as_larger"] = c.same_surface_as_larger;
    p["chosen"] = c.chosen;
    planes.push_back(std::move(p));
  }
  run["plane_candidates"] = std::move(planes);
  run["world_from_table"] = r.grounding.world_from_table;
  run["min_height_m"] = r.grounding.min_height_used_m;
  run["objects"] = r.grounding.objects.size();
  run["nodes"] = r.graph.nodes.size();
  const GroundingTimings& t = r.grounding.timings;
  run["timings_s"] = {
      {"cloud", t.cloud_s},     {"plane", t.plane_s},     {"segmentation", t.segmentation_s},
      {"objects", t.objects_s}, {"graph_total", build_s}, {"outputs", outputs_s}};
  // The times depend on it (docs/architecture.md, "Heap policy").
  run["heap_policy"] = to_string(heap_policy_in_effect());
  run["heap_huge_pages"] = to_string(huge_pages_in_effect());
  spdlog::debug("{}: build-graph times: grounding+graph {:.1f} ms, outputs {:.1f} ms",
                r.graph.scene, 1e3 * build_s, 1e3 * outputs_s);
  write_json_file(path, run);
}

// Builds one scene's outputs in a staging folder that appears whole at `out_folder`.
SceneOutcome build_one(const Scene& scene, VlmProvider& vlm, const BuildGraphArgs& a,
                       const fs::path& out_folder, bool have_graphviz) {
  GraphBuildOptions o;
  if (a.capture) o.grounding = capture_grounding_options();
  // auto: masks when the scene has them.
  o.grounding.segmentation = a.segmentation_choice.value_or(
      scene.masks.empty() ? Segmentation::kGeometric : Segmentation::kMasks);
  o.grounding.axes = a.axes_choice;
  // auto: the capture's split (capture_grounding_options) or the scene folders' depth steps.
  o.grounding.object_split = a.object_split_choice.value_or(o.grounding.object_split);
  o.grounding.seed = a.seed;
  o.prompt_folder = a.prompts;
  const auto t_start = std::chrono::steady_clock::now();
  GraphBuildResult r = build_graph(scene, vlm, o);
  const auto t_built = std::chrono::steady_clock::now();
  // The frame the nodes are in, and each node's id in labels.png (its grounded object's pixels).
  r.graph.world_from_cam = r.grounding.world_from_cam;
  for (std::size_t n = 0; n < r.graph.nodes.size(); ++n)
    r.graph.nodes[n].label_id = static_cast<int>(n) + 1;
  r.graph.provenance["tool"] = std::string("tasc ") + version() + " (git " + git_revision() + ")";
  r.graph.provenance["seed"] = std::to_string(a.seed);
  if (vlm.kind() == VlmKind::kOpenai) r.graph.provenance["vlm_model"] = a.openai.model;
  if (vlm.kind() == VlmKind::kOracle && a.oracle.any()) {
    r.graph.provenance["oracle_errors"] =
        "drop " + format_double(a.oracle.drop_relation) + ", spurious " +
        format_double(a.oracle.spurious_relation) + ", flip " + format_double(a.oracle.flip_sign) +
        ", swap " + format_double(a.oracle.swap_axis);
  }
  StagingFolder stage(out_folder, a.overwrite);
  write_graph_json(r.graph, stage.path() / "graph.json");
  write_graph_dot(r.graph, stage.path() / "graph.dot");
  for (std::size_t e = 0; e < r.graph.edges.size(); ++e) {
    if (r.overlay_png[e].empty()) continue;
    const auto& edge = r.graph.edges[e];
    write_file_atomically(stage.path() / "overlays" / (edge.actor + "__" + edge.target + ".png"),
                          r.overlay_png[e], true);
  }
  if (!scene.rgb.rgb.empty())
    write_grounding_overlay(scene, r.grounding, stage.path() / "grounding.png");
  write_labels_png(scene, r, stage.path() / "labels.png");
  if (a.ply) {
    for (std::size_t n = 0; n < r.graph.nodes.size(); ++n) {
      PointCloud c;
      c.points = r.grounding.objects[r.grounded_index[n]].points_world;
      c.frame = "world";
      write_ply(c, stage.path() / "objects" / (r.graph.nodes[n].id + ".ply"));
    }
  }
  const auto t_written = std::chrono::steady_clock::now();
  write_run_json(r, std::chrono::duration<double>(t_built - t_start).count(),
                 std::chrono::duration<double>(t_written - t_built).count(),
                 stage.path() / "run.json");
  SceneOutcome s;
  s.id = scene.id;
  s.nodes = r.graph.nodes.size();
  s.edges = r.graph.edges.size();
  if (scene.truth && !scene.truth->required.empty()) {
    RelationMetricOptions mo;
    mo.aff_tolerance_rad = a.aff_tolerance_rad;
    s.score = score_relations(r.graph, *scene.truth, mo);
  }
  stage.commit();
  // graph.png when Graphviz is installed (optional, outside the atomic folder contract).
  if (have_graphviz) {
    const std::string cmd = "dot -Tpng '" + (out_folder / "graph.dot").string() + "' -o '" +
                            (out_folder / "graph.png").string() + "' 2>/dev/null";
    if (std::system(cmd.c_str()) != 0)
      spdlog::warn("{}: graphviz could not draw graph.png", scene.id);
  }
  return s;
}

// relations.csv (docs/formats.md, columns: core/formats.hpp): one row per scored scene, then the
// summary row.

void write_relations_csv(const std::vector<SceneOutcome>& outcomes, const std::string& dataset,
                         const fs::path& path) {
  AtomicFileWriter w(path);
  CsvWriter csv(w.stream(), relations_csv_header());
  std::size_t n = 0, rel = 0, aff = 0, implied = 0;
  double objects = 0, kept = 0, rr = 0, err = 0;
  for (const auto& o : outcomes) {
    if (!o.score) continue;
    const auto& s = *o.score;
    std::string missing;
    for (const auto& m : s.missing) missing += (missing.empty() ? "" : ";") + m;
    csv.cell("scene")
        .cell(dataset)
        .cell(s.scene)
        .cell(s.n_objects)
        .cell(s.n_relations_kept)
        .cell(s.rel_rr)
        .cell(s.rel_success)
        .cell(s.aff_success)
        .cell(s.aff_error_rad)
        .cell(missing)
        .cell(s.aff_success_implied)
        .end_row();
    ++n;
    implied += s.aff_success_implied;
    rel += s.rel_success;
    aff += s.aff_success;
    objects += static_cast<double>(s.n_objects);
    kept += static_cast<double>(s.n_relations_kept);
    rr += s.rel_rr;
    err += s.aff_error_rad;
  }
  if (n > 0) {
    const double dn = static_cast<double>(n);
    // The summary row: means of the counts and of Rel-RR; Rel-SR and Aff-SR as rates.
    csv.cell("summary")
        .cell(dataset)
        .cell(std::to_string(n) + " scenes")
        .cell(objects / dn)
        .cell(kept / dn)
        .cell(rr / dn)
        .cell(static_cast<double>(rel) / dn)
        .cell(static_cast<double>(aff) / dn)
        .cell(err / dn)
        .cell("")
        .cell(static_cast<double>(implied) / dn)
        .end_row();
  }
  w.commit();
}

// The relations.csv of shards (build-graph --dataset --shard) merged into one: the scene rows
// sorted by scene id, the summary row recomputed with write_relations_csv. The same as an
// unsharded run's file when scene folders sort like their ids (true of synth's datasets).
void merge_relations_csv(const std::vector<std::string>& files, const fs::path& out) {
  std::map<std::string, std::pair<SceneOutcome, std::string>> scenes;  // scene -> outcome, file
  std::string dataset;
  for (const std::string& f : files) {
    const CsvTable t = read_csv_file(f);
    if (t.header != relations_csv_header())
      throw InputError(f, "header", "not a relations.csv header");
    for (const CsvRecord& rec : t.rows) {
      if (rec.fields[0] == "summary") continue;
      if (rec.fields[0] != "scene")
        throw InputError(f, t.where(rec, 0), "expected 'scene' or 'summary'");
      if (dataset.empty()) dataset = rec.fields[1];
      if (rec.fields[1] != dataset)
        throw InputError(f, t.where(rec, 1),
                         "dataset '" + rec.fields[1] + "', other files have '" + dataset + "'");
      const auto count = [&](std::size_t c) {
        const std::optional<long long> v = parse_int(rec.fields[c]);
        if (!v || *v < 0) throw InputError(f, t.where(rec, c), "expected a non-negative integer");
        return static_cast<std::size_t>(*v);
      };
      RelationScore s;
      s.scene = rec.fields[2];
      s.n_objects = count(3);
      s.n_relations_kept = count(4);
      s.rel_rr = t.number(rec, 5);
      s.rel_success = count(6) != 0;
      s.aff_success = count(7) != 0;
      s.aff_error_rad = t.number(rec, 8);
      s.aff_success_implied = count(10) != 0;
      std::stringstream missing(rec.fields[9]);
      for (std::string m; std::getline(missing, m, ';');) s.missing.push_back(m);
      SceneOutcome o;
      o.id = s.scene;
      o.score = s;
      const auto [it, inserted] = scenes.emplace(s.scene, std::make_pair(o, f));
      if (!inserted)
        throw InputError(f, "line " + std::to_string(rec.line),
                         "scene " + s.scene + " also in " + it->second.second);
    }
  }
  std::vector<SceneOutcome> outcomes;
  for (const auto& [id, o] : scenes) outcomes.push_back(o.first);
  fs::create_directories(out);
  write_relations_csv(outcomes, dataset, out / "relations.csv");
  spdlog::info("merged {} files ({} scenes) into {}", files.size(), outcomes.size(),
               (out / "relations.csv").string());
}

void run_build_graph(BuildGraphArgs a) {
  if (!a.merge.empty()) {
    if (a.out.empty()) throw UsageError("--out", "an output folder is required");
    if (!a.scenes.empty() || !a.dataset.empty() || !a.capture_rgb.empty())
      throw UsageError(
          "--merge", "merges relations.csv files; give no --scene/--dataset/--capture-rgb with it");
    return merge_relations_csv(a.merge, a.out);
  }
  const int modes = (!a.scenes.empty()) + (!a.dataset.empty()) + (!a.capture_rgb.empty());
  if (modes != 1) throw UsageError("--scene/--dataset/--capture-rgb", "give exactly one of them");
  if (!a.shard.empty() && a.dataset.empty())
    throw UsageError("--shard", "shards a --dataset build (by scene)");
  if (!a.capture_rgb.empty() && (a.capture_depth.empty() || a.intrinsics.empty())) {
    throw UsageError("--capture-rgb", "needs --capture-depth and --intrinsics too");
  }
  a.segmentation_choice = parse_choice("--segmentation", a.segmentation, segmentation_from_string,
                                       "auto, masks, geometric", true);
  a.axes_choice = *parse_choice("--axes", a.axes, object_axes_from_string, "pca, obb", false);
  a.object_split_choice = parse_choice("--object-split", a.object_split, object_split_from_string,
                                       "auto, depth, watershed-lccp", true);
  for (double p : {a.oracle.drop_relation, a.oracle.spurious_relation, a.oracle.flip_sign,
                   a.oracle.swap_axis}) {
    if (!(p >= 0.0 && p <= 1.0)) throw UsageError("--oracle-*", "probabilities must lie in [0, 1]");
  }
  a.oracle.seed = a.seed;
  VlmOptions vo;
  vo.provider = *parse_choice("--vlm", a.vlm, vlm_kind_from_string, names_of(kVlmKindNames), false);
  vo.openai = a.openai;
  vo.oracle_errors = a.oracle;
  std::unique_ptr<VlmProvider> vlm = make_vlm_provider(vo);
  // Looked up once, not per scene (graph.png is optional).
  const bool have_graphviz = std::system("command -v dot >/dev/null 2>&1") == 0;
  const fs::path out = a.out;

  if (!a.capture_rgb.empty()) {
    const Scene scene = load_capture(a.capture_rgb, a.capture_depth, a.intrinsics);
    a.capture = true;
    const auto s = build_one(scene, *vlm, a, out / scene.id, have_graphviz);
    spdlog::info("{}: {} nodes, {} edges -> {}", scene.id, s.nodes, s.edges,
                 (out / scene.id).string());
    return;
  }
  std::vector<fs::path> folders;
  std::string dataset_name, relations_name = "relations.csv";
  if (!a.dataset.empty()) {
    folders = list_dataset_scenes(a.dataset);
    dataset_name = fs::path(a.dataset).lexically_normal().filename().string();
    if (dataset_name.empty())
      dataset_name = fs::path(a.dataset).lexically_normal().parent_path().filename().string();
    if (!a.shard.empty()) {  // scene k of the sorted list goes to shard (k mod n) + 1
      const auto [i, n] = resolve_shard(a.shard);
      std::vector<fs::path> mine;
      for (std::size_t k = static_cast<std::size_t>(i - 1); k < folders.size();
           k += static_cast<std::size_t>(n))
        mine.push_back(folders[k]);
      spdlog::info("build-graph: shard {}/{}: {} of {} scenes", i, n, mine.size(), folders.size());
      folders = std::move(mine);
      relations_name = "relations.shard-" + std::to_string(i) + "-of-" + std::to_string(n) + ".csv";
    }
  } else {
    for (const auto& s : a.scenes) folders.emplace_back(s);
    dataset_name = "scenes";
  }
  std::vector<SceneOutcome> outcomes(folders.size());
  std::atomic<std::size_t> done{0};
  parallel_for(folders.size(), a.threads, [&](std::size_t i) {
    const Scene scene = load_scene(folders[i]);
    const fs::path rel =
        a.dataset.empty() ? fs::path(scene.id) : folders[i].lexically_relative(a.dataset);
    outcomes[i] = build_one(scene, *vlm, a, out / rel, have_graphviz);
    const std::size_t k = ++done;
    spdlog::info("[{}/{}] {}: {} nodes, {} edges{}", k, folders.size(), scene.id, outcomes[i].nodes,
                 outcomes[i].edges,
                 outcomes[i].score
                     ? (outcomes[i].score->rel_success ? ", required relation found"
                                                       : ", required relation MISSING")
                     : "");
  });
  const bool any_scores = std::any_of(outcomes.begin(), outcomes.end(),
                                      [](const SceneOutcome& o) { return o.score.has_value(); });
  if (any_scores) {
    write_relations_csv(outcomes, dataset_name, out / relations_name);
    spdlog::info("wrote {}", (out / relations_name).string());
  }
}

}  // namespace

void add_build_graph_command(CLI::App& sub) {
  auto a = std::make_shared<BuildGraphArgs>();
  sub.add_option("--scene", a->scenes, "scene folder(s) (scene.json, rgb.png, depth.png, ...)");
  sub.add_option("--dataset", a->dataset,
                 "a folder of scene folders (searched recursively for scene.json)");
  sub.add_option(
      "--shard", a->shard,
      "--dataset: i/n builds every n-th scene from the i-th (relations.shard-i-of-n.csv); "
      "auto: the Slurm array task's part (docs/cluster.md)");
  sub.add_option("--merge", a->merge,
                 "merge the relations.csv files of shards into <out>/relations.csv");
  sub.add_option("--capture-rgb", a->capture_rgb,
                 "a real capture: 8-bit RGB PNG (with --capture-depth, --intrinsics)");
  sub.add_option("--capture-depth", a->capture_depth, "the capture's 16-bit depth PNG");
  sub.add_option("--intrinsics", a->intrinsics,
                 "the capture's plain intrinsics JSON (fx, fy, cx/x_offset, ...)");
  sub.add_option("--out", a->out,
                 "output folder: <out>/<scene>/graph.json, graph.dot, overlays/, grounding.png, "
                 "labels.png, run.json; "
                 "<out>/relations.csv with ground truth")
      ->required();
  sub.add_option("--vlm", a->vlm,
                 "VLM provider: recorded (the scene's vlm/ replies), openai (live server), "
                 "oracle (ground truth), none (grounding only)")
      ->capture_default_str();
  sub.add_option("--segmentation", a->segmentation,
                 "auto (masks when the scene has them), masks, geometric")
      ->capture_default_str();
  sub.add_option("--axes", a->axes, "object axes: pca (TASC in-plane PCA) or obb (CGAL 3-D box)")
      ->capture_default_str();
  sub.add_option("--object-split", a->object_split,
                 "geometric split of touching objects: auto (watershed-lccp for "
                 "captures, depth for scene folders), depth, watershed-lccp")
      ->capture_default_str();
  sub.add_option("--prompts", a->prompts,
                 "folder with scene.txt / constraints.txt overriding the built-in prompts");
  sub.add_option("--threads", a->threads,
                 "scenes built in parallel (0 = all cores); outputs do not depend on it")
      ->capture_default_str();
  sub.add_flag("--ply", a->ply, "also write objects/<node>.ply (world frame)");
  sub.add_flag("--overwrite", a->overwrite, "replace existing per-scene output folders");
  sub.add_option("--seed", a->seed, "seed for RANSAC, OBB and oracle error injection")
      ->capture_default_str();
  sub.add_option("--vlm-base-url", a->openai.base_url,
                 "openai: server base URL ($TASC_VLM_BASE_URL)")
      ->capture_default_str();
  sub.add_option("--vlm-model", a->openai.model, "openai: model name ($TASC_VLM_MODEL)")
      ->capture_default_str();
  sub.add_option("--vlm-timeout", a->openai.timeout_s, "openai: seconds per request")
      ->capture_default_str();
  sub.add_option("--vlm-retries", a->openai.retries,
                 "openai: further attempts after timeouts and 5xx")
      ->capture_default_str();
  sub.add_option("--oracle-drop", a->oracle.drop_relation,
                 "oracle: probability of leaving out each true relation");
  sub.add_option("--oracle-spurious", a->oracle.spurious_relation,
                 "oracle: probability per scene of one spurious relation");
  sub.add_option("--oracle-flip", a->oracle.flip_sign,
                 "oracle: probability of flipping each constraint's sign");
  sub.add_option("--oracle-swap", a->oracle.swap_axis,
                 "oracle: probability of changing each constraint's actor axis");
  sub.add_option("--aff-tolerance-rad", a->aff_tolerance_rad,
                 "Aff-SR: largest constraint angle counted as right")
      ->capture_default_str();
  sub.callback([a] { run_build_graph(*a); });
}

}  // namespace tasc::cli
