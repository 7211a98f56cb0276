#pragma once
// Task success checks of a replay (docs/replay.md "Success checks"). The world is kinematic, so
// "resting" and "inside" are geometric tests on the objects' meshes at their current poses.
//   place   the actor is released, its centre lies within the target's footprint (the inscribed
//           ellipse of the target's box for round categories, the box otherwise), and its lowest
//           point is between place_below_m under and place_above_m over the target's top; the
//           relation's axis constraints (e.g. upright) hold within constraint_tolerance_rad
//   insert  the constraints hold within constraint_tolerance_rad, and the actor's lowest point
//           (its tip) is inside the target's opening: within the inner radius (radius - wall)
//           of the axis through the target's rim centre, below the rim and above the bottom
//   hit     the constraints hold (striking face toward the target) and the actor's lowest point
//           is within hit_radius_m of the target's top centre horizontally and hit_height_m of its
//           top vertically, while held
//   open    the actor is articulated (a drawer front on its hinge) and held, and its hinge angle
//           is at least open_angle_rad
//   other   any other verb: the constraints hold and the actor's lowest point is within the
//           target's footprint and place_above_m of its top
// A task of several relations in sequence (scale-fruits: banana, then orange onto the scale)
// succeeds when the last is judged satisfied and every earlier one still holds.
#include <string>

#include "tasc/core/math_constants.hpp"
#include "tasc/scene/scene.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {

enum class TaskKind { kPlace, kInsert, kHit, kOpen, kGeneric };
// "place", "put", "stack" ... -> place; "insert", "put in" -> insert; "hit", "hammer", "strike"
// -> hit; "open", "pull open" -> open; anything else generic. Case-insensitive, on the verb's
// words.
TaskKind task_kind_from_action(const std::string& action);
const char* to_string(TaskKind kind);

// When a relation is judged: a place (and any other verb) ends at the release of the actor; an
// insert and a hit are judged while the actor is held. The one statement of that rule: the trial
// loop judges by it and the simulated user releases by it.
enum class JudgedAt { kRelease, kWhileHeld };
JudgedAt judged_at(TaskKind kind);

struct TaskCheckOptions {
  double constraint_tolerance_rad = 0.26;  // ~15 degrees
  double place_below_m = 0.01;
  double place_above_m = 0.03;
  double insert_floor_clearance_m = 0.0;
  double hit_radius_m = 0.02;
  double hit_height_m = 0.01;
  double open_angle_rad = kPi / 4.0;  // 45 degrees: "open" for a hinged front
};

struct TaskStatus {
  bool satisfied = false;
  double constraint_error_rad = 0.0;  // worst constraint angle (0 without constraints)
  std::string detail;                 // why not, for logs
};

// Geometry of an object at its current pose that the checks and the simulated users use.
struct ObjectGeometry {
  Eigen::Vector3d lowest_world = Eigen::Vector3d::Zero();  // centroid of the lowest mesh vertices
  double bottom_z = 0.0, top_z = 0.0;                      // mesh extremes along world z
  Eigen::Vector3d top_centre_world = Eigen::Vector3d::Zero();  // centroid of the highest vertices
};
ObjectGeometry object_geometry(const WorldObject& object);
// The same for a mesh (object frame) placed at world_from_object.
ObjectGeometry mesh_geometry(const TriangleMesh& mesh, const Pose& world_from_object);

// Worst angle between R_actor a_i and s_i R_target b_i over the relation's constraints.
double relation_constraint_error(const RelationTruth& relation, const WorldObject& actor,
                                 const WorldObject& target);

TaskStatus check_task(const RelationTruth& relation, const WorldObject& actor,
                      const WorldObject& target, bool actor_held,
                      const TaskCheckOptions& options = {});
// Every relation of a sequence at once, in the world's current state (an actor is held when the
// world holds it). Unsatisfied with the first failing relation's detail ("<actor>: <why>").
// InputError("task", "actor/target", ...) for a relation naming an object the world lacks.
TaskStatus check_tasks(const std::vector<RelationTruth>& relations, const KinematicWorld& world,
                       const TaskCheckOptions& options = {});

}  // namespace tasc
