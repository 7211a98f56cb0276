#pragma once
// Replay of a logged trial (docs/replay.md, "Replaying a log"): the start configuration, and the
// two modes.
//   commands: re-execute the logged user commands (u, w, gripper) through a method in the
//             kinematic world (the open loop of issue 6);
//   track:    follow the logged TCP poses with the differential IK under the FR3 limits, and say
//             per frame how well, which joints sit at their bounds, where the arm deadlocks and
//             where it cannot follow: is a trial recorded on another arm feasible on an FR3?
// Every pose here is base_from_tcp (our traces; recordings converted by tasc_recording.hpp).
#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tasc/core/json_io.hpp"
#include "tasc/robot/inverse_kinematics.hpp"
#include "tasc/sim/replay.hpp"

namespace tasc {

// "commands", "track".
enum class ReplayMode { kCommands, kTrack };
const char* to_string(ReplayMode mode);
ReplayMode parse_replay_mode(const std::string& text,
                             const std::string& argument = "--replay-mode");

// How the replay's first joint configuration was chosen: the logged q1..q7, or IK of the first
// logged pose.
enum class StartSource { kLoggedJoints, kInverseKinematics };
const char* to_string(StartSource source);

struct StartConfiguration {
  StartSource source = StartSource::kLoggedJoints;
  Vector7d q_rad = Vector7d::Zero();
  Vector7d seed_rad = Vector7d::Zero();  // IK seed (the ready posture or --q0)
  double position_error_m = 0.0;         // |FK(q) - first logged pose|
  double rotation_error_rad = 0.0;
  int solutions_found = 0;  // reachable IK attempts (branches) among those tried
};

// The IK options of a start configuration: every seed tried, nearest to the seed kept.
InverseKinematicsOptions start_ik_options();

// Bounded IK of the trace's first pose within model's limit set, the solution nearest q_seed
// among those found (InverseKinematicsOptions::nearest_to_seed). An unreachable pose (errors above
// the IK tolerances, 1e-6 m and 1e-5 rad) is bad input: InputError(trace.source,
// "frame F, column '<pose_column>'", ...) with the errors and the limit set. An empty trace too.
StartConfiguration start_configuration_from_pose(
    const Fr3Model& model, const Trace& trace, const Vector7d& q_seed,
    const std::string& pose_column, const InverseKinematicsOptions& ik = start_ik_options());
// The logged q1..q7 of the first tick, checked against the limits (InputError naming the column).
StartConfiguration start_configuration_from_joints(const Fr3Model& model, const Trace& trace);

// ---- commands ------------------------------------------------------------------------------

struct OpenLoopResult {
  Trace trace;                   // the re-executed trial, our trace format
  double max_deviation_m = 0.0;  // |TCP - logged TCP|, worst tick
  double mean_deviation_m = 0.0;
  double max_rotation_deviation_rad = 0.0;  // geodesic angle to the logged orientation, worst tick
  TraceStats stats;
};
// Re-executes the logged user commands (u, w, gripper) through `method` from q_start (inside the
// limits) and compares the TCP path, tick by tick before each step, with the logged one.
OpenLoopResult run_open_loop(const ReplayScene& scene, const Trace& logged, MethodId method,
                             const ReplayOptions& options, const Vector7d& q_start);
// The same from the logged first joint configuration (q1..q7 required).
OpenLoopResult run_open_loop(const ReplayScene& scene, const Trace& logged, MethodId method,
                             const ReplayOptions& options);

// ---- track ---------------------------------------------------------------------------------

struct TrackOptions {
  // A frame is followed when the TCP is within both tolerances of the logged pose at its end.
  double follow_tolerance_m = 1e-3;
  double follow_tolerance_rad = 0.01;
  // A joint is "at its limit" within this of q_min or q_max, or where the admissible speed toward
  // the bound is below 1 % of its top speed (hardware set: a joint stops short of its bound).
  double at_limit_margin_rad = 1e-3;
  // Called after each frame (done, total), e.g. for progress on stderr.
  std::function<void(std::size_t, std::size_t)> progress;
  void validate() const;  // InputError("TrackOptions", field, ...)
};

struct TrackFrame {
  long long frame = 0;  // the log's frame id
  double t_s = 0.0;
  Pose logged = Pose::Identity();    // base_from_tcp of the log
  Pose achieved = Pose::Identity();  // FK of q at the end of the frame
  double position_error_m = 0.0, rotation_error_rad = 0.0;
  bool following = true;
  bool limited = false;     // a joint speed or position bound cut the motion during the frame
  bool deadlocked = false;  // commanded motion not followed for the deadlock time, up to this frame
  unsigned joints_at_limit =
      0;  // bit j: joint j + 1 at a limit (TrackOptions::at_limit_margin_rad)
  Vector7d q_rad = Vector7d::Zero();
};

// A run of consecutive frames the FR3 could not follow.
struct TrackSegment {
  std::size_t first = 0, last = 0;  // indices into TrackResult::frames
  double max_position_error_m = 0.0, max_rotation_error_rad = 0.0;
  unsigned joints_at_limit = 0;  // union over the segment
  bool deadlocked = false;
};

struct TrackResult {
  std::vector<TrackFrame> frames;
  double max_position_error_m = 0.0, mean_position_error_m = 0.0, max_rotation_error_rad = 0.0;
  std::optional<std::size_t> first_not_following;  // where the FR3 stops following the log
  std::vector<TrackSegment> not_following;
  std::size_t frames_limited = 0;
  std::array<std::size_t, kFr3Joints> frames_at_limit{};  // per joint
  std::optional<std::size_t> first_deadlock;
  std::size_t deadlocks = 0;  // episodes
  bool feasible() const { return not_following.empty(); }
};

// Follows the logged poses from q_start: frame i is reached over t_i - t_(i-1) in world.substeps
// differential-IK steps, each aiming at the logged pose of the frame's end (twist = pose error /
// time left, clipped to the Cartesian limits), every step through the limit guard. Uses world's
// limit set, IK, deadlock rule and Cartesian limits; no objects. Throws std::logic_error if the
// guard ever fires (a bug).
TrackResult run_track(const Trace& logged, const Vector7d& q_start, const WorldOptions& world,
                      const TrackOptions& options);

// replayed.csv of track mode (docs/formats.md, "replayed.csv (track)") and the summary figures
// for replay.json.
std::string format_track_csv(const TrackResult& result);
OrderedJson track_summary_json(const TrackResult& result);
OrderedJson start_json(const StartConfiguration& start);

}  // namespace tasc
