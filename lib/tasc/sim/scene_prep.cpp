// Scene preparation: a replay scene's graph, its node-to-object match and each node's grasp
// candidates, with the evidence of which candidates the world would accept.
#include "tasc/sim/replay.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/robot/franka_hand.hpp"

namespace tasc {

std::vector<GraspCandidate> box_grasps(const GraphNode& node, int count) {
  // Top-down grasps across the minor in-plane axis, spread along the major one: what a person
  // would try on an object seen from above; used when the antipodal sampler finds nothing (a top
  // view shows the upper half of a lying cylinder, with no antipodal pair of normals).
  std::vector<GraspCandidate> out;
  const double width = node.extents_m.y();
  if (!(width > 0.0) || width > kFrankaHandMaxOpening_m || count < 1) return out;
  const Eigen::Vector3d x0 = node.axes_world.col(0), up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y = (node.axes_world.col(1) - node.axes_world.col(1).dot(up) * up).normalized();
  const Eigen::Vector3d z = -up, x = y.cross(z);
  for (int k = 0; k < count; ++k) {
    const double s = count == 1 ? 0.0 : (static_cast<double>(k) / (count - 1) - 0.5) * 0.5 * node.extents_m.x();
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

std::unique_ptr<ReplayScene> prepare_replay_scene(const Scene& scene, std::shared_ptr<VlmProvider> vlm,
                                                  const SceneSetupOptions& options) {
  if (!vlm) throw std::invalid_argument("prepare_replay_scene: no VLM provider");
  if (!scene.truth) throw InputError((scene.folder / "scene.json").string(), "truth", "replay needs the scene's ground truth");
  auto out = std::make_unique<ReplayScene>();
  out->id = scene.id;
  out->truth = *scene.truth;
  out->objects = world_objects_from_truth(scene);
  GraphBuildResult built = build_graph(scene, *vlm, options.graph);
  out->graph = std::move(built.graph);
  out->node_for_object = match_nodes_to_truth(out->graph, out->truth, options.match_radius_m);

  // Grasp candidates per node: antipodal sampler on the node's points, the rest of the scene as
  // obstacles, thinned by farthest point sampling, with the jaw-flip twins.
  Eigen::Index total = 0;
  for (const GroundedObject& g : built.grounding.objects) total += g.points_world.cols();
  Eigen::Matrix3Xd scene_points(3, total);
  Eigen::Index at = 0;
  for (const GroundedObject& g : built.grounding.objects) {
    scene_points.middleCols(at, g.points_world.cols()) = g.points_world;
    at += g.points_world.cols();
  }
  SupportPlane table;  // synthetic scenes: z = 0 is the table top in the world frame
  for (std::size_t n = 0; n < out->graph.nodes.size(); ++n) {
    std::vector<GraspCandidate> grasps;
    const GroundedObject& g = built.grounding.objects[built.grounded_index[n]];
    AntipodalOptions ao;
    ao.max_attempts = options.antipodal_attempts;
    ao.object = out->graph.nodes[n].id;
    if (g.points_world.cols() > ao.normal_neighbours) {
      const std::uint64_t seed = Rng(options.seed).fork(n).next_u64();
      grasps = sample_antipodal_grasps(g.points_world, scene_points, table, ao, seed);
      grasps = with_jaw_flips(farthest_point_subset(grasps, options.grasps_per_node, seed));
    }
    // What the antipodal sampler misses on a top view: top-down grasps of the parts that fit the
    // hand, side grasps of upright objects.
    for (auto extra : {slab_grasps(out->graph.nodes[n], g.points_world), side_grasps(out->graph.nodes[n], g.points_world)})
      for (const GraspCandidate& c : with_jaw_flips(extra)) grasps.push_back(c);
    if (grasps.size() < 2) grasps = with_jaw_flips(box_grasps(out->graph.nodes[n], options.box_grasps));
    if (grasps.empty()) grasps = with_jaw_flips(rim_pinch_grasps(out->graph.nodes[n], options.rim_pinches));
    out->context.node_grasps.push_back(std::move(grasps));
  }
  out->context.graph = &out->graph;
  // TASC-minus's pair queries go to the same provider, with the nodes' points for the overlays.
  std::vector<Eigen::Matrix3Xd> node_points;
  if (provider_reads_images(*vlm))
    for (std::size_t n = 0; n < out->graph.nodes.size(); ++n)
      node_points.push_back(built.grounding.objects[built.grounded_index[n]].points_world);
  out->vlm = vlm;
  out->pairs = std::make_unique<VlmPairQueries>(
      vlm, PairQueryScene{scene.id, scene.folder, &out->truth, options.graph.prompt_folder}, out->graph,
      std::move(node_points));
  out->context.pairs = out->pairs.get();
  // Graspable from evidence: the candidates against the world's attach rule.
  out->grasp_evidence = check_grasps_against_world(out->graph, out->context.node_grasps, out->node_for_object,
                                                   KinematicWorld(out->objects, WorldOptions{}));
  for (const NodeGraspEvidence& ev : out->grasp_evidence) {
    if (ev.candidates == 0) spdlog::info("{}: {} is not graspable: {}", out->id, ev.node, ev.reason);
    else if (!ev.object.empty() && ev.world_accepts == 0)
      spdlog::debug("{}: none of the {} grasp candidates of {} is accepted by the world", out->id, ev.candidates, ev.node);
  }
  // How far the methods' grasp candidates are from the valid grasps of the true object: logged,
  // since a candidate far from every valid grasp makes grasp assistance pull the wrong way.
  if (spdlog::should_log(spdlog::level::debug)) {
    const KinematicWorld world(out->objects, WorldOptions{});
    for (std::size_t o = 0; o < out->truth.objects.size(); ++o) {
      const int n = out->graph.node_index(out->node_for_object[o]);
      if (n < 0) continue;
      std::vector<double> angles;
      for (const GraspCandidate& c : out->context.node_grasps[static_cast<std::size_t>(n)]) {
        double best = 10.0;
        for (const GraspFrame& f : world.grasp_frames(o))
          best = std::min(best, geodesic_angle(f.world_from_grasp.linear(), c.world_from_grasp.linear()));
        angles.push_back(best);
      }
      std::sort(angles.begin(), angles.end());
      std::string list;
      for (double a : angles) list += format_fixed(a, 2) + " ";
      spdlog::debug("{}: {} grasp candidates vs valid grasps (rad): {}", out->id, out->truth.objects[o].name, list);
    }
  }
  return out;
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
