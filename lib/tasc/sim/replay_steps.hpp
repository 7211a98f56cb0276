#pragma once
// Pieces shared by the replay engine's loops (closed loop in trial_loop.cpp, logs in
// log_replay.cpp): internal to lib/tasc/sim.
#include <string>
#include <vector>

#include "tasc/assist/method.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/sim/world.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

// One tick of a trace: the user's command of this tick with the state it was issued in.
TraceTick trace_tick(double t_s, const Eigen::Vector3d& lin, const Eigen::Vector3d& rot,
                     GripperCommand gripper, const std::vector<std::string>& events,
                     const KinematicWorld& world, const MethodOutput& out);

// What a method sees on a tick: the TCP pose and the user's command.
MethodInput method_input(const KinematicWorld& world, const Eigen::Vector3d& lin,
                         const Eigen::Vector3d& rot, GripperCommand gripper);

// What the method learns on the next tick from the world's grasp report: the attach (with the
// node of the attached object) or the release.
HandEvent hand_event(const ReplayScene& scene, const KinematicWorld::StepReport& rep);

}  // namespace tasc
