#pragma once
// From one RGB-D scene to its interaction graph (TASC paper Sec. III-B and the constraint query
// of Sec. III-D):
//   1. ground objects in 3-D (perception: given masks, or table plane + segmentation);
//   2. ask the VLM for the objects and the candidate actor-action-target interactions;
//   3. match the named objects to grounded ones (same name for masks; else the 2-D hints the model
//      gave, optimal one-to-one); named objects that cannot be grounded are dropped with a warning;
//   4. for every candidate edge, render the axis overlay of the pair and ask for the constraints.
// With the `none` provider every grounded object becomes a node object_<k> (or its mask name) and
// there are no edges.
#include <filesystem>
#include <string>
#include <vector>

#include "tasc/graph/graph.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {

struct GraphBuildOptions {
  GroundingOptions grounding;
  std::filesystem::path prompt_folder;  // empty: the built-in templates (configs/prompts/)
  bool query_constraints = true;
  // Render each edge's axis overlay (GraphBuildResult::overlay_png, and the image the constraint
  // query shows the VLM). Off, the graph is the same and overlay_png holds empty strings: for a
  // caller that keeps only the graph and a provider that reads no image (replay's preparation).
  bool render_overlays = true;
};

struct GraphBuildResult {
  InteractionGraph graph;
  GroundingResult grounding;
  // Per node (same order as graph.nodes): index into grounding.objects.
  std::vector<std::size_t> grounded_index;
  // Per edge: the axis-overlay PNG (encoded bytes) shown to the VLM; empty without constraints.
  std::vector<std::string> overlay_png;
  std::vector<std::string> warnings;  // named objects not grounded, edges dropped, ...
};

// Where a constraint query comes from: the scene and the prompt templates.
struct PairQueryScene {
  std::string id;
  std::filesystem::path folder;
  const SceneTruth* truth = nullptr;    // for the oracle
  std::filesystem::path prompt_folder;  // empty: the built-in templates
};
// The constraint query of a (actor, target) pair of nodes: their axis overlay (from the nodes'
// points) and the constraints prompt filled with `action`. build_graph asks it with the edge's
// verb; TASC-minus's pair queries with kPairQueryAction. Without render_overlay the query has no
// image (for a provider that never looks at one: rendering it is most of a warm run's pair cost).
ConstraintQuery make_constraint_query(const PairQueryScene& scene, const GraphNode& actor,
                                      const Eigen::Matrix3Xd& actor_points_world,
                                      const GraphNode& target,
                                      const Eigen::Matrix3Xd& target_points_world,
                                      const std::string& action, bool render_overlay = true);

// Throws InputError for bad scene data or a malformed VLM reply (naming its source), tasc::Error
// when a live VLM cannot be reached. `vlm` must be safe to call from several threads when
// builds run in parallel (all providers here are).
GraphBuildResult build_graph(const Scene& scene, VlmProvider& vlm,
                             const GraphBuildOptions& options);

}  // namespace tasc
