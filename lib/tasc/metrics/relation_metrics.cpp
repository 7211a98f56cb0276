#include "tasc/metrics/relation_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "tasc/assist/alignment.hpp"
#include "tasc/core/assignment.hpp"
#include "tasc/core/error.hpp"

namespace tasc {

namespace {

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

std::vector<std::string> match_nodes_to_truth(const InteractionGraph& graph,
                                              const SceneTruth& truth, double match_radius_m) {
  std::vector<std::vector<double>> cost(truth.objects.size(),
                                        std::vector<double>(graph.nodes.size()));
  for (std::size_t i = 0; i < truth.objects.size(); ++i)
    for (std::size_t j = 0; j < graph.nodes.size(); ++j)
      cost[i][j] =
          (truth.objects[i].world_from_object.translation() - graph.nodes[j].centre_world).norm();
  const std::vector<int> match = optimal_assignment(cost, match_radius_m);
  std::vector<std::string> out(truth.objects.size());
  for (std::size_t i = 0; i < truth.objects.size(); ++i)
    if (match[i] >= 0) out[i] = graph.nodes[static_cast<std::size_t>(match[i])].id;
  return out;
}

Eigen::Matrix3d implied_alignment(const InteractionGraph& graph, const GraphEdge& edge) {
  const GraphNode* an = graph.find_node(edge.actor);
  const GraphNode* tn = graph.find_node(edge.target);
  if (!an || !tn) throw InputError(graph.scene, "edges", "edge names an unknown node");
  std::vector<AlignmentTerm> terms;
  for (const auto& c : edge.constraints) {
    AlignmentTerm t;
    t.a = an->axes_world.col(c.actor_axis);
    t.b = tn->axes_world.col(c.target_axis);
    t.sign = c.sign;
    terms.push_back(t);
  }
  return solve_alignment(terms).rotation;
}

double constraint_error_rad(const Eigen::Matrix3d& R, const RelationTruth& rel,
                            const SceneTruth& truth) {
  auto object_of = [&](const std::string& name) -> const ObjectTruth& {
    for (const auto& o : truth.objects)
      if (o.name == name) return o;
    throw InputError("ground truth", "relations", "unknown object '" + name + "'");
  };
  const Eigen::Matrix3d A = object_of(rel.actor).axes_world(),
                        B = object_of(rel.target).axes_world();
  double worst = 0.0;
  for (const auto& c : rel.constraints) {
    worst = std::max(worst, angle_between(R * A.col(c.actor_axis), c.sign * B.col(c.target_axis)));
  }
  return worst;
}

RelationScore score_relations(const InteractionGraph& graph, const SceneTruth& truth,
                              const RelationMetricOptions& options) {
  if (truth.required.empty())
    throw InputError(graph.scene, "ground_truth/required", "no required relation to score");
  RelationScore s;
  s.scene = graph.scene;
  s.n_objects = graph.nodes.size();
  s.n_relations_kept = graph.edges.size();
  s.rel_rr = relation_reduction_ratio(s.n_objects, s.n_relations_kept);
  s.node_for_object = match_nodes_to_truth(graph, truth, options.match_radius_m);
  auto node_of = [&](const std::string& object_name) -> std::string {
    for (std::size_t i = 0; i < truth.objects.size(); ++i)
      if (truth.objects[i].name == object_name) return s.node_for_object[i];
    throw InputError(graph.scene, "ground_truth/relations",
                     "relation names unknown object '" + object_name + "'");
  };
  s.rel_success = true;
  s.aff_success = true;
  bool stated = true;  // every recovered required edge states constraints (where the truth has any)
  for (std::size_t r : truth.required) {
    if (r >= truth.relations.size())
      throw InputError(graph.scene, "ground_truth/required", "index out of range");
    const RelationTruth& rel = truth.relations[r];
    const std::string actor = node_of(rel.actor), target = node_of(rel.target);
    const GraphEdge* edge =
        actor.empty() || target.empty() ? nullptr : graph.find_edge(actor, target);
    if (!edge) {
      s.missing.push_back(rel.actor + "-" + rel.action + "-" + rel.target);
      s.rel_success = false;
      s.aff_success = false;
      continue;
    }
    s.aff_error_rad = std::max(s.aff_error_rad,
                               constraint_error_rad(implied_alignment(graph, *edge), rel, truth));
    if (edge->constraints.empty() && !rel.constraints.empty()) stated = false;
  }
  if (s.aff_error_rad > options.aff_tolerance_rad) s.aff_success = false;
  s.aff_success_implied = s.aff_success;
  s.aff_success = s.aff_success && stated;
  return s;
}

}  // namespace tasc
