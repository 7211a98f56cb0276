#pragma once
// Which objects the methods can grasp, from evidence (docs/replay.md "Graspable"): a node is
// graspable when it has at least one grasp candidate (antipodal sampler, else top-down box grasps,
// else rim / edge pinches of a large flat object). The same candidates are checked against the
// world's attach rule (KinematicWorld::matching_grasp): the count the world would reject is
// reported per scene (run.json), and the tests require every actor to have one it accepts.
#include <string>
#include <vector>

#include "tasc/graph/graph.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {

// Top-down grasps of the parts of a lying object that fit the hand: stations every 2 cm over the
// middle half of its in-plane major axis (as box_grasps), the centre first; where the node's
// points in the station's slab are narrower (across the minor axis) than the hand opens, less its
// clearance, one grasp across them, the TCP half the slab's width (at most a pad length) below
// its top (a hammer's handle, whose head makes the box too wide for box_grasps).
std::vector<GraspCandidate> slab_grasps(const GraphNode& node, const Eigen::Matrix3Xd& points_world,
                                        const FrankaHandModel& hand = {});
// Side grasps of an upright object (taller than 5 cm): of 12 horizontal approaches through its
// vertical axis at the node's centre height, jaws horizontal (a mug or a can grasped around its
// body), those whose width across the closing line fits the hand and whose part on the palm's
// side of the TCP fits between the fingers (2nd to 98th percentile of the points: depth-noise
// outliers inflate the box). A drawer front or a long box gets none, a mug none through its
// handle.
std::vector<GraspCandidate> side_grasps(const GraphNode& node, const Eigen::Matrix3Xd& points_world,
                                        const FrankaHandModel& hand = {});

// Edge pinch grasps of a node too wide for the hand across every in-plane direction but thin
// enough to pinch: the hand comes in horizontally toward the centre, its jaws closing vertically
// across the rim, the pad centre half a pad length inside the edge and half a pad width below the
// top. A round outline (in-plane extents within 15 %) gets `count` pinches around its rim, any
// other outline the midpoints of its four edges. Empty when the object is taller than the hand
// opens (nothing to pinch) or narrow enough for a top-down grasp (box_grasps).
std::vector<GraspCandidate> rim_pinch_grasps(const GraphNode& node, int count,
                                             const FrankaHandModel& hand = {});
// Why a node with no candidate cannot be grasped ("" when a top-down or pinch grasp fits it).
std::string ungraspable_reason(const GraphNode& node, const FrankaHandModel& hand = {});

struct NodeGraspEvidence {
  std::string node;    // graph node id
  std::string object;  // matched ground-truth object, "" when none
  std::size_t candidates = 0;
  std::size_t world_accepts = 0;  // candidates the world's attach rule accepts for `object`
  std::string reason;             // no candidate: why (ungraspable_reason)
};
// Per node: its candidates checked against `world` (objects at their start poses).
std::vector<NodeGraspEvidence> check_grasps_against_world(
    const InteractionGraph& graph, const std::vector<std::vector<GraspCandidate>>& node_grasps,
    const std::vector<std::string>& node_for_object, const KinematicWorld& world);

}  // namespace tasc
