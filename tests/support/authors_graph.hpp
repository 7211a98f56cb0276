#pragma once
// The authors' cached simulation graph (../shared/reference/tasc.md): six objects and five
// interactions. Tests place the nodes where they need them; the edges are the authors'.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tasc/graph/graph.hpp"

namespace tasc::test {

inline std::vector<GraphEdge> authors_graph_edges() {
  return {{"hammer", "hammer", "block", {{1, 2, -1}}, true},
          {"hammer", "place", "plate", {}, true},
          {"banana", "place", "plate", {}, true},
          {"marker", "insert", "mug", {{0, 2, 1}}, true},
          {"mug", "place", "plate", {{2, 2, 1}}, true}};
}

// The graph with one node per (id, centre); extents and point counts as given.
inline InteractionGraph authors_graph_with(
    const std::vector<std::pair<std::string, Eigen::Vector3d>>& nodes,
    const Eigen::Vector3d& extents_m = Eigen::Vector3d::Zero(), std::size_t point_count = 0) {
  InteractionGraph g;
  for (const auto& [id, c] : nodes) {
    GraphNode n;
    n.id = id;
    n.name = id;
    n.centre_world = c;
    n.extents_m = extents_m;
    n.point_count = point_count;
    g.nodes.push_back(n);
  }
  g.edges = authors_graph_edges();
  return g;
}

}  // namespace tasc::test
