// Scene preparation: a replay scene's graph, its node-to-object match and each node's grasp
// candidates, with the evidence of which candidates the world would accept.
#include "tasc/sim/replay.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>

#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/robot/franka_hand.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/sim/prepared_cache.hpp"

namespace tasc {

std::vector<GraspCandidate> box_grasps(const GraphNode& node, int count) {
  // Top-down grasps across the minor in-plane axis, spread along the major one: what a person
  // would try on an object seen from above; used when the antipodal sampler finds nothing (a top
  // view shows the upper half of a lying cylinder, with no antipodal pair of normals).
  std::vector<GraspCandidate> out;
  const double width = node.extents_m.y();
  if (!(width > 0.0) || width > kFrankaHandMaxOpening_m || count < 1) return out;
  const Eigen::Vector3d x0 = node.axes_world.col(0), up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y =
      (node.axes_world.col(1) - node.axes_world.col(1).dot(up) * up).normalized();
  const Eigen::Vector3d z = -up, x = y.cross(z);
  for (int k = 0; k < count; ++k) {
    const double s =
        count == 1 ? 0.0 : (static_cast<double>(k) / (count - 1) - 0.5) * 0.5 * node.extents_m.x();
    GraspCandidate c;
    Eigen::Matrix3d R;
    R << x, y, z;
    c.world_from_grasp = make_pose(R, node.centre_world + s * x0);
    c.width_m = width;
    c.score = 0.5;
    c.object = node.id;
    out.push_back(c);
  }
  return out;
}

namespace {

// Stage 1, the expensive part (cached): the graph and, per node, its grasp candidates: the
// antipodal sampler on the node's points, the rest of the scene as obstacles, thinned by farthest
// point sampling, with the jaw-flip twins; then the fallbacks.
PreparedSceneParts compute_prepared_parts(const Scene& scene, VlmProvider& vlm,
                                          const SceneSetupOptions& options,
                                          GroundingResult& grounding) {
  GraphBuildOptions graph_options = options.graph;
  graph_options.render_overlays = provider_reads_images(vlm);  // only the graph is kept
  GraphBuildResult built = build_graph(scene, vlm, graph_options);
  PreparedSceneParts parts;
  parts.graph = std::move(built.graph);
  parts.grounded_index = std::move(built.grounded_index);
  grounding = std::move(built.grounding);
  Eigen::Index total = 0;
  for (const GroundedObject& g : grounding.objects) total += g.points_world.cols();
  Eigen::Matrix3Xd scene_points(3, total);
  Eigen::Index at = 0;
  for (const GroundedObject& g : grounding.objects) {
    scene_points.middleCols(at, g.points_world.cols()) = g.points_world;
    at += g.points_world.cols();
  }
  const HandObstacles obstacles(scene_points);  // indexed once, shared by every node
  SupportPlane table;  // synthetic scenes: z = 0 is the table top in the world frame
  for (std::size_t n = 0; n < parts.graph.nodes.size(); ++n) {
    std::vector<GraspCandidate> grasps;
    const GraphNode& node = parts.graph.nodes[n];
    const GroundedObject& g = grounding.objects[parts.grounded_index[n]];
    AntipodalOptions ao;
    ao.max_attempts = options.antipodal_attempts;
    ao.object = node.id;
    if (g.points_world.cols() > ao.normal_neighbours) {
      const std::uint64_t seed = Rng(options.seed).fork(n).next_u64();
      grasps = sample_antipodal_grasps(g.points_world, obstacles, table, ao, seed);
      grasps = with_jaw_flips(farthest_point_subset(grasps, options.grasps_per_node, seed));
    }
    // What the antipodal sampler misses on a top view: top-down grasps of the parts that fit the
    // hand, side grasps of upright objects.
    for (auto extra : {slab_grasps(node, g.points_world), side_grasps(node, g.points_world)})
      for (const GraspCandidate& c : with_jaw_flips(extra)) grasps.push_back(c);
    if (grasps.size() < 2) grasps = with_jaw_flips(box_grasps(node, options.box_grasps));
    if (grasps.empty()) grasps = with_jaw_flips(rim_pinch_grasps(node, options.rim_pinches));
    parts.node_grasps.push_back(std::move(grasps));
  }
  return parts;
}

// The scene with its images: itself, or loaded again from its folder when it came from
// load_scene_description (a run that expected the cache to hold it).
class SceneWithImages {
 public:
  explicit SceneWithImages(const Scene& scene) : scene_(&scene) {
    if (!scene_has_images(scene)) {
      loaded_ = load_scene(scene.folder);
      scene_ = &*loaded_;
    }
  }
  SceneWithImages(const SceneWithImages&) = delete;
  SceneWithImages& operator=(const SceneWithImages&) = delete;
  const Scene& get() const { return *scene_; }

 private:
  const Scene* scene_;
  std::optional<Scene> loaded_;
};

// How far the methods' grasp candidates are from the valid grasps of the true object: logged,
// since a candidate far from every valid grasp makes grasp assistance pull the wrong way.
void log_grasp_angles(const ReplayScene& s) {
  const KinematicWorld world(s.objects, WorldOptions{});
  for (std::size_t o = 0; o < s.truth.objects.size(); ++o) {
    const int n = s.graph.node_index(s.node_for_object[o]);
    if (n < 0) continue;
    std::vector<double> angles;
    for (const GraspCandidate& c : s.context.node_grasps[static_cast<std::size_t>(n)]) {
      double best = 10.0;
      for (const GraspFrame& f : world.grasp_frames(o))
        best = std::min(best,
                        geodesic_angle(f.world_from_grasp.linear(), c.world_from_grasp.linear()));
      angles.push_back(best);
    }
    std::sort(angles.begin(), angles.end());
    std::string list;
    for (double a : angles) list += format_fixed(a, 2) + " ";
    spdlog::debug("{}: {} grasp candidates vs valid grasps (rad): {}", s.id,
                  s.truth.objects[o].name, list);
  }
}

// Stage 2, cheap (recomputed on every load): the world, the node-to-object match, the pair
// queries and the grasp evidence. `grounding` is the one the parts were built on, or null (a
// cached entry): then it is computed again only when the provider looks at the nodes' points.
std::unique_ptr<ReplayScene> assemble_replay_scene(const Scene& scene,
                                                   std::shared_ptr<VlmProvider> vlm,
                                                   const SceneSetupOptions& options,
                                                   PreparedSceneParts parts,
                                                   const GroundingResult* grounding) {
  auto out = std::make_unique<ReplayScene>();
  out->id = scene.id;
  out->truth = *scene.truth;
  out->objects = world_objects_from_truth(scene);
  out->graph = std::move(parts.graph);
  out->context.node_grasps = std::move(parts.node_grasps);
  out->node_for_object = match_nodes_to_truth(out->graph, out->truth, options.match_radius_m);
  out->context.graph = &out->graph;
  // TASC-minus's pair queries go to the same provider, with the nodes' points for the overlays.
  std::vector<Eigen::Matrix3Xd> node_points;
  if (provider_reads_images(*vlm)) {
    GroundingResult again;
    if (!grounding) {
      const SceneWithImages full(scene);
      again = ground_objects(full.get(), options.graph.grounding);
      grounding = &again;
    }
    for (const std::size_t g : parts.grounded_index) {
      if (g >= grounding->objects.size())
        throw InputError(scene.folder.string(), "grounding",
                         "the cached graph's grounding index does not fit the scene");
      node_points.push_back(grounding->objects[g].points_world);
    }
  }
  out->vlm = vlm;
  out->pairs = std::make_unique<VlmPairQueries>(
      vlm, PairQueryScene{scene.id, scene.folder, &out->truth, options.graph.prompt_folder},
      out->graph, std::move(node_points));
  out->context.pairs = out->pairs.get();
  // Graspable from evidence: the candidates against the world's attach rule.
  out->grasp_evidence =
      check_grasps_against_world(out->graph, out->context.node_grasps, out->node_for_object,
                                 KinematicWorld(out->objects, WorldOptions{}));
  for (const NodeGraspEvidence& ev : out->grasp_evidence) {
    if (ev.candidates == 0)
      spdlog::info("{}: {} is not graspable: {}", out->id, ev.node, ev.reason);
    else if (!ev.object.empty() && ev.world_accepts == 0)
      spdlog::debug("{}: none of the {} grasp candidates of {} is accepted by the world", out->id,
                    ev.candidates, ev.node);
  }
  if (spdlog::should_log(spdlog::level::debug)) log_grasp_angles(*out);
  return out;
}

// A live model's answers are not a function of the scene's files: never cached.
bool cacheable(const VlmProvider& vlm) { return vlm.kind() != VlmKind::kOpenai; }

}  // namespace

std::unique_ptr<ReplayScene> prepare_replay_scene(const Scene& scene,
                                                  std::shared_ptr<VlmProvider> vlm,
                                                  const SceneSetupOptions& options,
                                                  const PreparedSceneCache* cache) {
  if (!vlm) throw std::invalid_argument("prepare_replay_scene: no VLM provider");
  if (!scene.truth)
    throw InputError((scene.folder / "scene.json").string(), "truth",
                     "replay needs the scene's ground truth");
  std::string key, key_material;
  if (cache && cacheable(*vlm)) {
    key_material = prepared_scene_key_material(scene, vlm->name(), options);
    key = prepared_scene_key(key_material);
    if (std::optional<PreparedSceneParts> hit = cache->load(key, scene.id)) {
      spdlog::debug("{}: prepared scene from the cache ({})", scene.id,
                    cache->entry_path(key).string());
      return assemble_replay_scene(scene, vlm, options, std::move(*hit), nullptr);
    }
  }
  GroundingResult grounding;
  const SceneWithImages full(scene);
  PreparedSceneParts parts = compute_prepared_parts(full.get(), *vlm, options, grounding);
  if (!key.empty()) cache->store(key, key_material, scene.id, parts);
  return assemble_replay_scene(scene, vlm, options, std::move(parts), &grounding);
}

std::size_t grasp_candidate_count(const ReplayScene& scene) {
  std::size_t n = 0;
  for (const NodeGraspEvidence& ev : scene.grasp_evidence) n += ev.candidates;
  return n;
}

std::size_t world_rejected_candidate_count(const ReplayScene& scene) {
  std::size_t n = 0;
  for (const NodeGraspEvidence& ev : scene.grasp_evidence) n += ev.candidates - ev.world_accepts;
  return n;
}

}  // namespace tasc
