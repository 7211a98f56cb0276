#include "tasc/graph/graph_builder.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <iomanip>
#include <set>
#include <sstream>

#include "tasc/core/error.hpp"
#include "tasc/core/text.hpp"
#include "tasc/graph/axis_overlay.hpp"
#include "tasc/scene/image_codec.hpp"

namespace tasc {

namespace {

std::string encode_rgb_png(const RgbImage& rgb) {
  if (rgb.rgb.empty()) return {};
  const std::vector<std::uint8_t> png =
      encode_png(ImageView{rgb.rgb.data(), rgb.width_px, rgb.height_px, 3, 8,
                           3 * static_cast<std::size_t>(rgb.width_px), ChannelOrder::rgb});
  return std::string(png.begin(), png.end());
}

std::string unique_id(const std::string& name, std::set<std::string>& used) {
  const std::string base = identifier_from_name(name);
  std::string id = base;
  for (int k = 2; used.count(id); ++k) id = base + "_" + std::to_string(k);
  used.insert(id);
  return id;
}

std::string size_text(const Eigen::Vector3d& e) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << e.x() << " x " << e.y() << " x " << e.z() << " m";
  return s.str();
}

GraphNode node_from(const GroundedObject& g, const std::string& id, const std::string& name) {
  GraphNode n;
  n.id = id;
  n.name = name;
  n.centre_world = g.centre_world;
  n.axes_world = g.axes_world;
  n.extents_m = g.extents_m;
  n.point_count = static_cast<std::size_t>(g.points_world.cols());
  return n;
}

}  // namespace

ConstraintQuery make_constraint_query(const PairQueryScene& scene, const GraphNode& actor,
                                      const Eigen::Matrix3Xd& actor_points_world,
                                      const GraphNode& target,
                                      const Eigen::Matrix3Xd& target_points_world,
                                      const std::string& action, bool render_overlay) {
  ConstraintQuery cq;
  cq.scene_id = scene.id;
  cq.scene_folder = scene.folder;
  cq.actor_name = actor.name;
  cq.target_name = target.name;
  cq.action = action;
  cq.truth = scene.truth;
  cq.actor_axes_world = actor.axes_world;
  cq.target_axes_world = target.axes_world;
  if (render_overlay)
    cq.images = {{actor.id + "__" + target.id + ".png",
                  render_axis_overlay_png({actor.name, actor_points_world, actor.centre_world,
                                           actor.axes_world, actor.extents_m},
                                          {target.name, target_points_world, target.centre_world,
                                           target.axes_world, target.extents_m})}};
  cq.prompt =
      fill_template(prompt_template("constraints", scene.prompt_folder),
                    {{"actor", actor.name},
                     {"target", target.name},
                     {"action", action},
                     {"axes", "The " + actor.name + " measures " + size_text(actor.extents_m) +
                                  " along its axes 0, 1, 2; the " + target.name + " measures " +
                                  size_text(target.extents_m) + "."}});
  return cq;
}

namespace {

// Step 2: the scene query (the image goes along only to a live server).
SceneQuery scene_query(const Scene& scene, const VlmProvider& vlm,
                       const GraphBuildOptions& options) {
  SceneQuery sq;
  sq.scene_id = scene.id;
  sq.scene_folder = scene.folder;
  sq.truth = scene.truth ? &*scene.truth : nullptr;
  sq.camera = &scene.camera;
  std::string hint;
  sq.prompt = fill_template(prompt_template("scene", options.prompt_folder), {{"hint", hint}});
  if (vlm.kind() == VlmKind::kOpenai) sq.images = {{"rgb.png", encode_rgb_png(scene.rgb)}};
  return sq;
}

// Step 3: the grounded object each named object of the reply is (-1: none). First by name (masks
// carry names), then the rest by the reply's boxes and points (match_named_objects).
std::vector<int> match_reply_objects(const VlmSceneReply& reply,
                                     const std::vector<GroundedObject>& objects) {
  std::vector<int> match(reply.objects.size(), -1);
  std::vector<bool> taken(objects.size(), false);
  for (std::size_t i = 0; i < reply.objects.size(); ++i) {
    const std::string want = identifier_from_name(reply.objects[i].name);
    for (std::size_t j = 0; j < objects.size(); ++j) {
      if (!taken[j] && identifier_from_name(objects[j].label) == want) {
        match[i] = static_cast<int>(j);
        taken[j] = true;
        break;
      }
    }
  }
  std::vector<NamedHint> hints;
  std::vector<std::size_t> hint_of;
  std::vector<GroundedObject> free_objects;
  std::vector<std::size_t> free_index;
  for (std::size_t j = 0; j < objects.size(); ++j) {
    if (!taken[j]) {
      free_objects.push_back(objects[j]);
      free_index.push_back(j);
    }
  }
  for (std::size_t i = 0; i < reply.objects.size(); ++i) {
    if (match[i] >= 0) continue;
    hints.push_back({reply.objects[i].name, reply.objects[i].box_px, reply.objects[i].point_px});
    hint_of.push_back(i);
  }
  if (!hints.empty() && !free_objects.empty()) {
    const std::vector<int> m = match_named_objects(hints, free_objects);
    for (std::size_t h = 0; h < hints.size(); ++h)
      if (m[h] >= 0)
        match[hint_of[h]] = static_cast<int>(free_index[static_cast<std::size_t>(m[h])]);
  }
  return match;
}

// Step 3b: one node per matched reply object; returns the node id of each reply object ("" when
// it was not grounded, with a warning).
std::vector<std::string> add_matched_nodes(const VlmSceneReply& reply,
                                           const std::vector<int>& match,
                                           std::set<std::string>& used_ids, GraphBuildResult& out) {
  const auto& objects = out.grounding.objects;
  std::vector<std::string> node_of_reply(reply.objects.size());
  for (std::size_t i = 0; i < reply.objects.size(); ++i) {
    if (match[i] < 0) {
      out.warnings.push_back("'" + reply.objects[i].name +
                             "' named by the VLM could not be grounded");
      continue;
    }
    const std::string id = unique_id(reply.objects[i].name, used_ids);
    node_of_reply[i] = id;
    out.graph.nodes.push_back(
        node_from(objects[static_cast<std::size_t>(match[i])], id, reply.objects[i].name));
    out.grounded_index.push_back(static_cast<std::size_t>(match[i]));
  }
  return node_of_reply;
}

// Step 4: the reply's interactions between grounded nodes as edges, each with its axis
// constraints from a constraint query when options.query_constraints.
void add_edges(const Scene& scene, VlmProvider& vlm, const GraphBuildOptions& options,
               const VlmSceneReply& reply, const std::vector<std::string>& node_of_reply,
               GraphBuildResult& out) {
  const auto& objects = out.grounding.objects;
  InteractionGraph& g = out.graph;
  const SceneTruth* truth = scene.truth ? &*scene.truth : nullptr;
  auto reply_pos = [&](int index) {
    for (std::size_t i = 0; i < reply.objects.size(); ++i)
      if (reply.objects[i].index == index) return i;
    return reply.objects.size();  // the parser guarantees this does not happen
  };
  for (const auto& r : reply.relations) {
    const std::size_t a = reply_pos(r.actor), t = reply_pos(r.target);
    if (node_of_reply[a].empty() || node_of_reply[t].empty()) {
      out.warnings.push_back("interaction " + reply.objects[a].name + " -" + r.action + "-> " +
                             reply.objects[t].name + " dropped: an object was not grounded");
      continue;
    }
    GraphEdge e;
    e.actor = node_of_reply[a];
    e.action = r.action;
    e.target = node_of_reply[t];
    std::string overlay;
    if (options.query_constraints) {
      const GraphNode& an = *g.find_node(e.actor);
      const GraphNode& tn = *g.find_node(e.target);
      const GroundedObject& ag =
          objects[out.grounded_index[static_cast<std::size_t>(g.node_index(e.actor))]];
      const GroundedObject& tg =
          objects[out.grounded_index[static_cast<std::size_t>(g.node_index(e.target))]];
      ConstraintQuery cq = make_constraint_query(
          {scene.id, scene.folder, truth, options.prompt_folder}, an, ag.points_world, tn,
          tg.points_world, e.action, options.render_overlays);
      if (!cq.images.empty()) overlay = cq.images.front().png_bytes;
      e.constraints = vlm.query_constraints(cq);
      e.constraints_known = true;
    }
    out.overlay_png.push_back(std::move(overlay));
    g.edges.push_back(std::move(e));
  }
}

}  // namespace

GraphBuildResult build_graph(const Scene& scene, VlmProvider& vlm,
                             const GraphBuildOptions& options) {
  GraphBuildResult out;
  // 1. grounding
  out.grounding = ground_objects(scene, options.grounding);
  const auto& objects = out.grounding.objects;
  InteractionGraph& g = out.graph;
  g.scene = scene.id;
  g.provenance["vlm"] = vlm.name();
  g.provenance["segmentation"] = to_string(options.grounding.segmentation);
  g.provenance["axes"] = to_string(options.grounding.axes);
  g.provenance["world_frame"] =
      out.grounding.world_from_table ? "table plane" : "scene camera pose";

  std::set<std::string> used_ids;
  if (vlm.kind() == VlmKind::kNone) {  // the grounded objects alone, named by their labels
    for (std::size_t i = 0; i < objects.size(); ++i) {
      g.nodes.push_back(
          node_from(objects[i], unique_id(objects[i].label, used_ids), objects[i].label));
      out.grounded_index.push_back(i);
    }
    return out;
  }
  const VlmSceneReply reply = vlm.query_scene(scene_query(scene, vlm, options));
  const std::vector<std::string> node_of_reply =
      add_matched_nodes(reply, match_reply_objects(reply, objects), used_ids, out);
  add_edges(scene, vlm, options, reply, node_of_reply, out);
  for (const auto& w : out.warnings) spdlog::warn("{}: {}", scene.id, w);
  g.validate("graph of " + scene.id);
  return out;
}

}  // namespace tasc
