#pragma once
// Trial traces: one record per control tick of a (simulated or real) teleoperation trial, with the
// user's command, the end-effector pose and, optionally, joint positions and what the assistance
// method computed. On disk: CSV, one row per tick (columns and units in docs/formats.md, "Trial
// traces"). Frames: EEF pose is world_from_eef (world z up, metres); commands are twists in the
// world frame (m/s, rad/s).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/geometry/pose.hpp"

namespace tasc {

// Gripper command on a tick. CSV: "none", "open", "close".
enum class GripperCommand { kNone, kOpen, kClose };
const char* to_string(GripperCommand g);
// Inverse of to_string; nullopt for any other text.
std::optional<GripperCommand> gripper_command_from_string(std::string_view text);

struct TraceTick {
  double t_s = 0.0;  // time since trial start, strictly increasing
  Eigen::Vector3d user_lin_mps = Eigen::Vector3d::Zero();    // u_x, u_y, u_z
  Eigen::Vector3d user_rot_radps = Eigen::Vector3d::Zero();  // w_x, w_y, w_z
  GripperCommand gripper = GripperCommand::kNone;
  std::vector<std::string> events;  // discrete inputs on this tick, e.g. "key_up"
  Eigen::Vector3d eef_p_world = Eigen::Vector3d::Zero();  // eef_x, eef_y, eef_z (m)
  // Orientation as stored (unit within 1e-6; kept exactly so that CSV round trips are lossless).
  Eigen::Quaterniond eef_q_world =
      Eigen::Quaterniond::Identity();  // eef_qw, eef_qx, eef_qy, eef_qz
  Eigen::Matrix<double, 7, 1> q_rad = Eigen::Matrix<double, 7, 1>::Zero();  // q1..q7 (if has_q)
  Vector6d assist = Vector6d::Zero();  // assist_vx..vz (m/s), assist_wx..wz (rad/s) (if has_assist)
  std::string mode;                    // assistance mode / phase label (if has_mode)
  bool assisted = false;               // assistance applied on this tick (if has_mode)
  std::string goal;                    // method's current goal node (if has_goal)
  std::vector<double> belief;          // p per Trace::belief_nodes (if non-empty)
  std::string true_goal;               // the user's actual goal (if has_true_goal)
  // The gripper's state after the tick (if has_held): the id of the object the hand holds, "" when
  // it holds nothing. Closed-loop traces write the graph node of the attached object (or
  // "unknown" when no node matches it); `infer` switches phases on it when present.
  std::string held;

  Pose world_from_eef() const { return make_pose(eef_q_world, eef_p_world); }
  // Any non-zero user command: translation, rotation or gripper.
  bool has_user_input() const;
};

// The `held` value of a hand holding an object that matches no graph node.
inline constexpr const char* kUnknownHeld = "unknown";

struct Trace {
  std::string source;  // file it came from (for messages)
  bool has_q = false, has_assist = false, has_mode = false, has_goal = false, has_true_goal = false;
  bool has_held = false;
  std::vector<std::string> belief_nodes;  // column p_<node> for each, in this order
  std::vector<TraceTick> ticks;
  // Frame ids of a TASC recording (frame_id), one per tick; empty for our CSV (frame = tick index).
  std::vector<long long> frame_ids;
  // The frame id of tick i, for messages and per-frame outputs.
  long long frame_id(std::size_t i) const {
    return i < frame_ids.size() ? frame_ids[i] : static_cast<long long>(i);
  }
};

struct TraceStats {
  std::size_t ticks = 0;
  double duration_s = 0.0;     // last t_s - first t_s
  std::size_t inputs = 0;      // ticks with any non-zero user command
  double path_length_m = 0.0;  // sum of EEF position steps
};
TraceStats trace_stats(const Trace& trace);

// Checks the invariants the readers guarantee (finite values, strictly increasing time, unit
// quaternions, gripper/events syntax, belief sizes and range); throws InputError(source, field).
// write_trace_csv calls it with source "<trace>".
void validate_trace(const Trace& trace, const std::string& source);

// Our CSV format. Throws InputError(file, "line N, column 'x'", ...) on the first bad row.
Trace read_trace_csv(const std::filesystem::path& path);
Trace parse_trace_csv(const std::string& text, const std::string& source);
// Written atomically (temp + rename); numbers in shortest round-trip form.
void write_trace_csv(const Trace& trace, const std::filesystem::path& path);
std::string format_trace_csv(const Trace& trace);

// The TASC authors' per-frame recording CSV (frame_id, time_elapsed, assistance_mode,
// assistance_goal, is_assisted, user_action, assist_action, eef_pose, prob_distribution; JSON
// cells; optional `gripper`, our extension). Mapping in docs/formats.md, "TASC recording import".
// The poses stay in the recording's frames (simulation world, the log's EEF site); the
// conversion to our base/TCP frames and the writer are in tasc_recording.hpp.
Trace import_tasc_recording(const std::filesystem::path& path);
Trace parse_tasc_recording(const std::string& text, const std::string& source);

// Trace file formats: ours (docs/formats.md, trial traces) and the TASC authors' recording CSV.
enum class TraceFormat { kTasc, kTascRecording };
inline constexpr NameTable<TraceFormat, 2> kTraceFormatNames = {
    {{TraceFormat::kTasc, "tasc"}, {TraceFormat::kTascRecording, "tasc-recording"}}};
inline const char* to_string(TraceFormat f) { return detail::name_in(kTraceFormatNames, f); }
inline std::optional<TraceFormat> trace_format_from_string(std::string_view name) {
  return detail::value_in(kTraceFormatNames, name);
}
// A --format value: a format's name, or "auto", which guesses from the file's header (frame_id
// and time_elapsed: a recording). UsageError(argument) for other names.
TraceFormat resolve_trace_format(const std::filesystem::path& path, const std::string& format,
                                 const std::string& argument = "--format");
// Reads a trace in a format (read_trace_csv or import_tasc_recording).
Trace read_trace_file(const std::filesystem::path& path, TraceFormat format);

}  // namespace tasc
