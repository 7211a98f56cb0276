#pragma once
// Scene-level graph robustness (TASC paper Fig. 7):
//   Rel-RR  = 1 - k / (n (n - 1)), n graph nodes, k kept relations (edges)
//   Rel-SR  = share of scenes in which every required relation is recovered: an edge from the
//             node matched to the true actor to the node matched to the true target (the verb is
//             not compared: models phrase it differently)
//   Aff-SR  = share of scenes in which, in addition, the recovered constraints are right, judged
//             by the rotation they imply rather than by index equality (axis signs and indices
//             may legitimately differ between perception and ground truth): R_pred, the
//             alignment implied by the edge's constraints on the perceived axes, must satisfy
//             every true constraint on the true axes within `aff_tolerance_rad`. Judged on the
//             constraints the graph states: an edge without constraints fails (unless the true
//             relation has none either), even when the rest pose happens to satisfy the truth.
//   Aff-SR (implied) = the same without that rule: an edge without constraints counts as the
//             identity alignment (relations.csv column aff_success_implied).
// Nodes are matched to ground-truth objects by 3-D centre (optimal one-to-one assignment within
// `match_radius_m`), so that the names a model chose do not matter.
#include <string>
#include <vector>

#include "tasc/graph/graph.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct RelationMetricOptions {
  double match_radius_m = 0.05;       // node centre to true centre, for the node <-> object match
  double aff_tolerance_rad = 0.1745;  // 10 degrees: per true constraint, angle(R_pred a, s b)
};

struct RelationScore {
  std::string scene;
  std::size_t n_objects = 0;         // graph nodes
  std::size_t n_relations_kept = 0;  // graph edges
  double rel_rr = 1.0;
  bool rel_success = false;
  bool aff_success = false;
  bool aff_success_implied = false;  // aff_success without the stated-constraints rule
  double aff_error_rad = 0.0;        // worst constraint angle over the required relations
  std::vector<std::string> missing;  // required relations not recovered ("actor-action-target")
  std::vector<std::string> node_for_object;  // per true object: matched node id or ""
};

// Per true object (truth order): the matched node id, or "" (optimal assignment by centre
// distance, pairs farther than match_radius_m excluded).
std::vector<std::string> match_nodes_to_truth(const InteractionGraph& graph,
                                              const SceneTruth& truth, double match_radius_m);
// The alignment a graph edge's constraints imply on the perceived axes (identity without any).
Eigen::Matrix3d implied_alignment(const InteractionGraph& graph, const GraphEdge& edge);
// Worst angle (rad) between R a_i and s_i b_i over the true relation's constraints, on the true
// axes; 0 when the relation has none. InputError when the relation names an unknown object.
double constraint_error_rad(const Eigen::Matrix3d& R, const RelationTruth& relation,
                            const SceneTruth& truth);

// Throws InputError when the truth has no required relation (nothing to score).
RelationScore score_relations(const InteractionGraph& graph, const SceneTruth& truth,
                              const RelationMetricOptions& options = {});

}  // namespace tasc
