#include "tasc/graph/graph.hpp"

#include <algorithm>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/core/text.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {

std::string to_string(CandidateRule rule) {
  switch (rule) {
    case CandidateRule::kGraph:
      return "graph";
    case CandidateRule::kAllObjects:
      return "all";
    case CandidateRule::kReference:
      return "reference";
  }
  return "graph";
}

const GraphNode* InteractionGraph::find_node(const std::string& id) const {
  for (const auto& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}

int InteractionGraph::node_index(const std::string& id) const {
  for (std::size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].id == id) return static_cast<int>(i);
  return -1;
}

std::size_t InteractionGraph::out_degree(const std::string& id) const {
  return static_cast<std::size_t>(
      std::count_if(edges.begin(), edges.end(), [&](const GraphEdge& e) { return e.actor == id; }));
}

std::size_t InteractionGraph::in_degree(const std::string& id) const {
  return static_cast<std::size_t>(std::count_if(
      edges.begin(), edges.end(), [&](const GraphEdge& e) { return e.target == id; }));
}

const GraphEdge* InteractionGraph::find_edge(const std::string& actor,
                                             const std::string& target) const {
  for (const auto& e : edges)
    if (e.actor == actor && e.target == target) return &e;
  return nullptr;
}

std::vector<std::string> InteractionGraph::grasp_candidates(CandidateRule rule) const {
  std::vector<std::string> out;
  for (const auto& n : nodes) {
    const bool keep = rule == CandidateRule::kGraph ? out_degree(n.id) > 0
                      : rule == CandidateRule::kAllObjects
                          ? true
                          : !(out_degree(n.id) == 0 && in_degree(n.id) > 0);
    if (keep) out.push_back(n.id);
  }
  return out;
}

std::vector<std::string> InteractionGraph::interaction_candidates(const std::string& grasped,
                                                                  CandidateRule rule) const {
  std::vector<std::string> out;
  for (const auto& n : nodes) {
    if (n.id == grasped) continue;
    const bool keep =
        rule == CandidateRule::kAllObjects ? true : find_edge(grasped, n.id) != nullptr;
    if (keep) out.push_back(n.id);
  }
  return out;
}

void InteractionGraph::validate(const std::string& source) const {
  std::set<std::string> ids;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto& n = nodes[i];
    const std::string f = "/nodes/" + std::to_string(i);
    if (n.id.empty()) throw InputError(source, f + "/id", "empty node id");
    if (!ids.insert(n.id).second)
      throw InputError(source, f + "/id", "duplicate node id '" + n.id + "'");
    if (!n.centre_world.allFinite()) throw InputError(source, f + "/centre_m", "non-finite centre");
    if (!is_rotation(n.axes_world, 1e-6)) {
      throw InputError(source, f + "/axes",
                       "axes must be orthonormal and right-handed (a rotation)");
    }
    if (!n.extents_m.allFinite() || (n.extents_m.array() < 0.0).any()) {
      throw InputError(source, f + "/extents_m", "extents must be finite and non-negative");
    }
  }
  std::set<std::pair<std::string, std::string>> pairs;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const auto& e = edges[i];
    const std::string f = "/edges/" + std::to_string(i);
    if (!ids.count(e.actor))
      throw InputError(source, f + "/actor", "unknown node '" + e.actor + "'");
    if (!ids.count(e.target))
      throw InputError(source, f + "/target", "unknown node '" + e.target + "'");
    if (e.actor == e.target) throw InputError(source, f, "an object cannot act on itself");
    if (e.action.empty()) throw InputError(source, f + "/action", "empty action");
    if (!pairs.insert({e.actor, e.target}).second) {
      throw InputError(source, f, "a second edge " + e.actor + " -> " + e.target);
    }
    for (std::size_t k = 0; k < e.constraints.size(); ++k) {
      const auto& c = e.constraints[k];
      const std::string cf = f + "/constraints/" + std::to_string(k);
      if (c.actor_axis < 0 || c.actor_axis > 2)
        throw InputError(source, cf, "actor axis index outside 0..2");
      if (c.target_axis < 0 || c.target_axis > 2)
        throw InputError(source, cf, "target axis index outside 0..2");
      if (c.sign != 1 && c.sign != -1) throw InputError(source, cf, "sign must be +1 or -1");
    }
  }
}

double relation_reduction_ratio(std::size_t n, std::size_t k) {
  if (n < 2) return 1.0;
  return 1.0 - static_cast<double>(k) / static_cast<double>(n * (n - 1));
}

std::string node_id_from_name(const std::string& name) { return identifier_from_name(name); }

}  // namespace tasc
