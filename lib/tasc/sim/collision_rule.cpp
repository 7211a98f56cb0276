#include "tasc/sim/collision_rule.hpp"

namespace tasc {

ContactExemption final_stage_exemption(TaskKind kind) {
  switch (kind) {
    case TaskKind::kPlace:
    case TaskKind::kInsert:
      return ContactExemption::kTargetTopAndInterior;
    case TaskKind::kOpen:
      return ContactExemption::kTarget;
    case TaskKind::kHit:
    case TaskKind::kGeneric:
      return ContactExemption::kNone;
  }
  return ContactExemption::kNone;
}

CollisionRule collision_rule(const RelationTruth& relation, const KinematicWorld& world) {
  CollisionRule rule;
  rule.actor = world.object_index(relation.actor);
  rule.target = world.object_index(relation.target);
  rule.exemption = final_stage_exemption(task_kind_from_action(relation.action));
  return rule;
}

}  // namespace tasc
