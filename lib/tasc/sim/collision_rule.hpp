#pragma once
// The collision exceptions of a relation (docs/replay.md "Collisions"): a function of the
// relation's kind, so that a new task kind decides its own (the switch has no default).
#include "tasc/scene/scene.hpp"
#include "tasc/sim/collision.hpp"
#include "tasc/sim/task_check.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {

// place, insert: the actor is lowered onto or into the target, so touching the target's top and
// the inside of its opening is the task in the final stage; open: the held part's mount (the
// cabinet of a drawer front) while it is held; hit, generic: only the grasped object.
ContactExemption final_stage_exemption(TaskKind kind);

// The rule of a trial: the relation's actor and target in `world` and the exemption of its kind.
CollisionRule collision_rule(const RelationTruth& relation, const KinematicWorld& world);

}  // namespace tasc
