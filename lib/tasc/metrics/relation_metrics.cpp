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

RelationScore score_relations(const InteractionGraph& graph, const SceneTruth& truth,
                              const RelationMetricOptions& options) {
  if (truth.required.empty()) throw InputError(graph.scene, "ground_truth/required", "no required relation to score");
  RelationScore s;
  s.scene = graph.scene;
  s.n_objects = graph.nodes.size();
  s.n_relations_kept = graph.edges.size();
  s.rel_rr = relation_reduction_ratio(s.n_objects, s.n_relations_kept);

  std::vector<std::vector<double>> cost(truth.objects.size(), std::vector<double>(graph.nodes.size()));
  for (std::size_t i = 0; i < truth.objects.size(); ++i)
    for (std::size_t j = 0; j < graph.nodes.size(); ++j)
      cost[i][j] = (truth.objects[i].world_from_object.translation() - graph.nodes[j].centre_world).norm();
  const std::vector<int> match = optimal_assignment(cost, options.match_radius_m);
  s.node_for_object.resize(truth.objects.size());
  auto node_of = [&](const std::string& object_name) -> std::string {
    for (std::size_t i = 0; i < truth.objects.size(); ++i)
      if (truth.objects[i].name == object_name) return match[i] < 0 ? "" : graph.nodes[static_cast<std::size_t>(match[i])].id;
    throw InputError(graph.scene, "ground_truth/relations", "relation names unknown object '" + object_name + "'");
  };
  auto object_of = [&](const std::string& name) -> const ObjectTruth& {
    for (const auto& o : truth.objects)
      if (o.name == name) return o;
    throw InputError(graph.scene, "ground_truth/relations", "unknown object '" + name + "'");
  };
  for (std::size_t i = 0; i < truth.objects.size(); ++i) s.node_for_object[i] = match[i] < 0 ? "" : graph.nodes[static_cast<std::size_t>(match[i])].id;

  s.rel_success = true;
  s.aff_success = true;
  for (std::size_t r : truth.required) {
    if (r >= truth.relations.size()) throw InputError(graph.scene, "ground_truth/required", "index out of range");
    const RelationTruth& rel = truth.relations[r];
    const std::string actor = node_of(rel.actor), target = node_of(rel.target);
    const GraphEdge* edge = actor.empty() || target.empty() ? nullptr : graph.find_edge(actor, target);
    if (!edge) {
      s.missing.push_back(rel.actor + "-" + rel.action + "-" + rel.target);
      s.rel_success = false;
      s.aff_success = false;
      continue;
    }
    // The rotation the recovered constraints imply, on the perceived axes.
    const GraphNode& an = *graph.find_node(actor);
    const GraphNode& tn = *graph.find_node(target);
    std::vector<AlignmentTerm> terms;
    for (const auto& c : edge->constraints) {
      AlignmentTerm t;
      t.a = an.axes_world.col(c.actor_axis);
      t.b = tn.axes_world.col(c.target_axis);
      t.sign = c.sign;
      terms.push_back(t);
    }
    const Eigen::Matrix3d R_pred = solve_alignment(terms).rotation;
    const Eigen::Matrix3d A_true = object_of(rel.actor).axes_world();
    const Eigen::Matrix3d B_true = object_of(rel.target).axes_world();
    for (const auto& c : rel.constraints) {
      const double err = angle_between(R_pred * A_true.col(c.actor_axis), c.sign * B_true.col(c.target_axis));
      s.aff_error_rad = std::max(s.aff_error_rad, err);
    }
  }
  if (s.aff_error_rad > options.aff_tolerance_rad) s.aff_success = false;
  return s;
}

}  // namespace tasc
