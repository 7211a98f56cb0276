#pragma once
// Collisions of the replay world (docs/replay.md "Collisions"): the Franka Hand (palm and fingers
// as boxes) and the held object against every other object's mesh and the table. Contact deeper
// than kContactTolerance_m is a disturbance of the scene (the trial fails `disturbed`), except
// with the grasped object and, in the final stage of a relation whose kind allows it, with the
// target's top and interior (collision_rule.hpp). The geometry (CGAL AABB trees, inside tests)
// stays in collision.cpp; this header speaks Eigen and std only.
//
// Frames: world = FR3 base, z up, the table top is the plane z = 0; TCP frame of the Franka Hand:
// z = approach (palm toward the fingertips), y = closing direction, x = y cross z.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/grasp/grasp.hpp"

namespace tasc {

struct WorldObject;

// Penetration allowed before a contact counts: 2 mm. Why: the meshes are chords of curved
// surfaces (a 48-segment revolve of a 4 cm radius deviates by 0.09 mm, a 32-segment one of 9 mm
// by 0.04 mm), objects rest exactly on the table (depth 0), and the simulated user's hand is
// placed with 2 mm position noise, so a graze of that size is within what the model can resolve;
// a 5 mm keyboard press (one tick at 0.1 m/s) into an object is more than twice it and counts.
inline constexpr double kContactTolerance_m = 0.002;

// The Franka Hand as three boxes (grasp.hpp's FrankaHandModel: pads, fingers and the palm near
// them; the grasp frame is the TCP frame) with each finger's inner face at its own distance from
// the TCP along y: +left_inner_m (the finger on +y), -right_inner_m, each in 0..max_opening/2.
// Order: left finger, right finger, palm (names: kHandPartNames).
inline constexpr const char* kHandPartNames[] = {"left_finger", "right_finger", "palm"};
std::vector<HandBox> franka_hand_boxes(const FrankaHandModel& hand, double left_inner_m,
                                       double right_inner_m);

// Which contacts with the target a relation allows in its final stage.
enum class ContactExemption {
  kNone,                  // only the grasped object is exempt
  kTargetTopAndInterior,  // also the target's upward-facing surfaces and the inside of its opening
  kTarget                 // the whole target while the actor is held: an articulated part (a drawer
                          // front) is mounted on it and touches it at the hinge
};
const char* to_string(ContactExemption e);

// The trial's relation as the collision check needs it (collision_rule.hpp builds it).
struct CollisionRule {
  int actor = -1, target = -1;  // object indices; -1: none
  ContactExemption exemption = ContactExemption::kNone;
};

struct Contact {
  std::string part;    // left_finger, right_finger, palm (kHandPartNames), held
  std::string object;  // the object touched, or "table"
};

// Built once per world from the objects' meshes (object frames); checks one configuration.
// Thread-compatible: const methods only after construction.
class CollisionChecker {
 public:
  CollisionChecker(const std::vector<WorldObject>& objects, const CollisionRule& rule,
                   double tolerance_m = kContactTolerance_m, const FrankaHandModel& hand = {});
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  // The first contact deeper than the tolerance (table first, then objects in index order; the
  // fingers, the palm, then the held object), or none. `objects` at their current poses (same order
  // and shapes as at construction); `held` the held object's index or -1; `hand_closed` the gripper
  // state (closed without an object: fingers shut; closed on one: each finger at the object's
  // surface along its closing line).
  std::optional<Contact> first_contact(const std::vector<WorldObject>& objects,
                                       const Pose& world_from_tcp, bool hand_closed,
                                       int held) const;
  // Final stage of the rule: the actor is held and its lowest point lies over the target's
  // footprint (its box in the target's x, y).
  bool final_stage(const std::vector<WorldObject>& objects, int held) const;
  const CollisionRule& rule() const { return rule_; }
  double tolerance_m() const { return tolerance_m_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  CollisionRule rule_;
  double tolerance_m_;
  FrankaHandModel hand_;
};

}  // namespace tasc
