#pragma once
// The Franka Hand (fr3.md), defined once: grasp planning, the simulated world, the synthetic
// object library and the GraspNet reader all use these.

namespace tasc {

// The two fingers open to at most 0.04 m each: 0.08 m between the jaws.
inline constexpr double kFrankaHandMaxOpening_m = 0.08;

}  // namespace tasc
