#pragma once
// The TASC authors' per-frame recording CSV, both ways, and the frame conventions between it and
// our traces (docs/formats.md, "TASC recording").
//
// A recording's `eef_pose` is world_from_eef of robosuite's end-effector site in the simulation
// world frame (robot0_eef_pos / robot0_eef_quat), or the same from the real robot's TF; its
// commands are twists in that world frame. Our traces hold base_from_tcp of the FR3 (the world of
// our scenes is the FR3 base frame) and twists in the base frame. Two fixed transforms relate
// them, both parameters:
//   base_from_tcp = inverse(world_from_base) * world_from_eef * eef_from_tcp
//   twist_base    = R(world_from_base)^T * twist_world        (commands are not re-based on the
//                                                              TCP point: they are what the user
//                                                              asked of the hand)
// The reader (import_tasc_recording, trace.hpp) keeps the recording's frames, since `infer` pairs
// a recording with a graph in the same world frame; replay and export convert explicitly.
#include <filesystem>
#include <string>

#include "tasc/geometry/pose.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

// Where robosuite puts the Panda's base (robot0_base) on its default table arena: x = -0.16 - L/2
// for the 0.8 m table (Panda's base_xpos_offset["table"]), on its 0.912 m mount, not rotated. The
// authors' tabletop may differ (their table top is at 0.9 m): read robot0_base's position from
// their environment and pass it (`--world-from-base`) when it does.
inline const Eigen::Vector3d kRobosuitePandaBaseInWorld_m{-0.56, 0.0, 0.912};

struct RecordingFrames {
  // Our FR3 base frame in the recording's world frame. Default: robosuite's Panda base above.
  Pose world_from_base = make_pose(Eigen::Matrix3d::Identity(), kRobosuitePandaBaseInWorld_m);
  // Our TCP in the recording's EEF frame. Default identity: robosuite's Panda hand and the Franka
  // Hand are both mounted -pi/4 about the flange z, so the axes agree; robosuite's grip site
  // sits a few millimetres from our TCP along z (a parameter, not guessed here).
  Pose eef_from_tcp = Pose::Identity();

  // InputError(source, field) when a transform is not rigid (rotation in SO(3) within 1e-9).
  void validate(const std::string& source) const;
};

// Recording frames (world_from_eef, world twists) -> ours (base_from_tcp, base twists).
// Everything else is copied. `frames` must be valid.
Trace tcp_trace_from_recording(const Trace& recording, const RecordingFrames& frames);
// The inverse: ours -> recording frames.
Trace recording_from_tcp_trace(const Trace& trace, const RecordingFrames& frames);

// Our trace (base_from_tcp) as the authors' recording CSV: the nine columns of their recorder
// plus `gripper` (our extension; their loaders read columns by name and ignore it). Joint
// positions, events and the true goal have no column and are left out. frame_id = the trace's
// frame ids, else the tick index. validate_trace first (InputError(source "<trace>", ...)).
std::string format_tasc_recording(const Trace& trace, const RecordingFrames& frames);
// Written atomically (temp + rename).
void write_tasc_recording(const Trace& trace, const std::filesystem::path& path,
                          const RecordingFrames& frames);

}  // namespace tasc
