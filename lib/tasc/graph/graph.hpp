#pragma once
// The interaction graph (TASC paper Sec. III-B): nodes are grounded objects, a directed edge
// actor -> target is a candidate interaction with its verb and, once queried, the axis
// constraints between the two objects. Candidate goal sets per phase come from it:
//   grasp phase:        nodes that can act on others (out-degree > 0)
//   interaction phase:  the targets of the grasped node's out-edges
// and the TASC-minus baseline ignores the graph (every object is a candidate).
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct GraphNode {
  std::string id;    // unique, [A-Za-z0-9_.-]; the VLM's name made an identifier
  std::string name;  // as the VLM (or ground truth) named it
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();  // metres
  // Canonical axes (columns 0, 1, 2), world frame, right-handed; TASC convention: axis 2 = table
  // normal, axis 0 = major in-plane direction.
  Eigen::Matrix3d axes_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d extents_m = Eigen::Vector3d::Zero();  // box size along axes 0, 1, 2
  std::size_t point_count = 0;                          // points of the object's cloud
  int label_id = 0;  // the object's id in the run's labels.png (16-bit instance image); 0 = none
};

struct GraphEdge {
  std::string actor;   // node id
  std::string action;  // verb, may have several words
  std::string target;  // node id
  std::vector<AxisConstraint> constraints;
  bool constraints_known = false;  // false until the constraint query has answered
};

// Which candidate sets a method uses.
enum class CandidateRule {
  kGraph,       // TASC: grasp = out-degree > 0, interaction = targets of the grasped node
  kAllObjects,  // TASC-minus: grasp = every node, interaction = every other node
  kReference,   // the authors' code: grasp = every node except leaves (out 0, in > 0)
};
std::string to_string(CandidateRule rule);

class InteractionGraph {
 public:
  std::string scene;                              // scene id
  std::map<std::string, std::string> provenance;  // vlm provider, segmentation, version, ...
  // The camera pose the nodes are expressed in: the scene's, or estimated from the table plane
  // (captures); absent in graphs written before it was recorded.
  std::optional<Pose> world_from_cam;
  std::vector<GraphNode> nodes;  // in a stable order (as built)
  std::vector<GraphEdge> edges;

  const GraphNode* find_node(const std::string& id) const;  // nullptr when absent
  int node_index(const std::string& id) const;              // -1 when absent
  std::size_t out_degree(const std::string& id) const;
  std::size_t in_degree(const std::string& id) const;
  const GraphEdge* find_edge(const std::string& actor, const std::string& target) const;

  // Node ids, in node order. `grasped` is the held node's id; it is never a candidate.
  std::vector<std::string> grasp_candidates(CandidateRule rule) const;
  std::vector<std::string> interaction_candidates(const std::string& grasped,
                                                  CandidateRule rule) const;

  // Throws InputError(source, field, ...) on duplicate node ids, edges naming unknown nodes,
  // self-edges, duplicate edges, non-finite numbers, axes that are not a rotation, constraint
  // axis indices outside 0..2 or signs other than +-1.
  void validate(const std::string& source) const;
};

// Relation-robustness ratio of the paper: 1 - k / (n (n - 1)) for n objects and k kept
// relations (all ordered pairs are possible relations). 1 for n < 2.
double relation_reduction_ratio(std::size_t n_objects, std::size_t n_relations_kept);

// A node id from a free-form name (tasc::identifier_from_name): "Wood Block" -> "wood_block".
std::string node_id_from_name(const std::string& name);

}  // namespace tasc
