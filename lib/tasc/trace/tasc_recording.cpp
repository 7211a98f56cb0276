// The TASC authors' per-frame recording CSV: reader, writer and the frame conversion. Cells
// holding lists and objects are JSON and are parsed with nlohmann-json (never evaluated); every
// problem of a row names its line, its frame id and the column.
#include "tasc/trace/tasc_recording.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <sstream>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {

namespace {

// Recorded poses come from float32 simulators: allow a looser orthonormality than our own files.
constexpr double kRecordingRigidTol = 1e-5;
// The fixed transforms given by a user are exact (typed or computed in double).
constexpr double kFrameRigidTol = 1e-9;

// The authors' recorder's columns, in their order; then ours (optional when reading).
enum RecordingColumn {
  kFrameId,
  kTime,
  kMode,
  kGoal,
  kAssisted,
  kUserAction,
  kAssistAction,
  kEefPose,
  kProb,
  kColumns
};
constexpr std::array<const char*, kColumns> kRecordingColumns = {
    "frame_id",    "time_elapsed",  "assistance_mode", "assistance_goal",  "is_assisted",
    "user_action", "assist_action", "eef_pose",        "prob_distribution"};
constexpr const char* kGripperColumn = "gripper";  // our extension

// Python's spellings, as their recorder writes them.
constexpr const char* kTrue = "True";
constexpr const char* kFalse = "False";
constexpr const char* kNoGoal = "None";

// Where a row's cell is: "line N, frame F, column 'c'" (no frame while the frame id is unread).
class RowPlace {
 public:
  RowPlace(const CsvTable& table, const CsvRecord& row) : table_(table), row_(row) {}
  void set_frame(long long frame) { frame_ = frame; }
  std::string operator()(std::size_t col) const {
    return "line " + std::to_string(row_.line) +
           (frame_ ? ", frame " + std::to_string(*frame_) : std::string()) + ", column '" +
           table_.header[col] + "'";
  }

 private:
  const CsvTable& table_;
  const CsvRecord& row_;
  std::optional<long long> frame_;
};

Json parse_cell(const CsvTable& table, const CsvRecord& row, const RowPlace& at, std::size_t col,
                const std::string& expected) {
  const std::string& text = row.fields[col];
  try {
    return parse_json(text, table.source, 16);
  } catch (const InputError& e) {
    throw InputError(table.source, at(col),
                     "expected " + expected + ", got invalid JSON ('" + text.substr(0, 60) +
                         "': " + e.field() + ")");
  } catch (const Json::exception& e) {
    throw InputError(table.source, at(col), "expected " + expected + ": " + e.what());
  }
}

Vector6d six_numbers(const CsvTable& table, const CsvRecord& row, const RowPlace& at,
                     std::size_t col) {
  const Json j = parse_cell(table, row, at, col, "a JSON list of 6 numbers");
  if (!j.is_array() || j.size() != 6)
    throw InputError(table.source, at(col), "expected a JSON list of 6 numbers");
  Vector6d v;
  for (std::size_t i = 0; i < 6; ++i) {
    if (!j[i].is_number())
      throw InputError(table.source, at(col), "expected a JSON list of 6 numbers");
    v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  }
  if (!v.allFinite()) throw InputError(table.source, at(col), "non-finite entry");
  return v;
}

bool parse_bool(const std::string& s, bool* out) {
  if (s == kTrue || s == "true" || s == "1")
    *out = true;
  else if (s == kFalse || s == "false" || s == "0")
    *out = false;
  else
    return false;
  return true;
}

Pose parse_pose_cell(const CsvTable& table, const CsvRecord& row, const RowPlace& at,
                     std::size_t col) {
  const Json pose = parse_cell(table, row, at, col, "a JSON 4x4 matrix");
  Eigen::Matrix4d M;
  try {
    M = require_matrix(pose, 4, 4, table.source, at(col));
  } catch (const InputError& e) {
    throw InputError(table.source, at(col), "expected a JSON 4x4 matrix: " + e.problem());
  }
  // A rigid transform: rotation orthonormal with det +1 (a mirrored, left-handed frame is refused).
  return pose_from_matrix(M, table.source, at(col), kRecordingRigidTol);
}

// The recording's probabilities of one frame; adds new ids to `nodes` in order of appearance.
std::map<std::string, double> parse_probabilities(const CsvTable& table, const CsvRecord& row,
                                                  const RowPlace& at, std::size_t col,
                                                  std::vector<std::string>& nodes) {
  const Json prob = parse_cell(table, row, at, col, "a JSON object {id: p}");
  if (!prob.is_object()) throw InputError(table.source, at(col), "expected a JSON object {id: p}");
  std::map<std::string, double> b;
  for (auto it = prob.begin(); it != prob.end(); ++it) {
    const double p = it.value().is_number() ? it.value().get<double>() : std::nan("");
    if (!(p >= 0.0 && p <= 1.0))
      throw InputError(table.source, at(col),
                       "probability of '" + it.key() + "' must be a number in [0, 1]");
    if (it.key().empty() || it.key().find_first_of(",\"\n\r") != std::string::npos)
      throw InputError(table.source, at(col), "bad goal id '" + it.key() + "'");
    b[it.key()] = p;
    if (std::find(nodes.begin(), nodes.end(), it.key()) == nodes.end()) nodes.push_back(it.key());
  }
  return b;
}

// T <- left * T * right for every pose; twists rotated by left's rotation.
Trace change_frames(const Trace& in, const Pose& left, const Pose& right) {
  Trace out = in;
  const Eigen::Matrix3d R = left.linear();
  for (TraceTick& t : out.ticks) {
    const Pose T = left * t.world_from_eef() * right;
    t.eef_p_world = T.translation();
    t.eef_q_world = quaternion_from_wxyz(quaternion_to_wxyz(Eigen::Quaterniond(T.linear())));
    t.user_lin_mps = R * t.user_lin_mps;
    t.user_rot_radps = R * t.user_rot_radps;
    t.assist.head<3>() = R * t.assist.head<3>();
    t.assist.tail<3>() = R * t.assist.tail<3>();
  }
  return out;
}

std::string json_list(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + format_double(v[i]);
  return s + "]";
}

std::string json_pose(const Pose& T) {
  const Eigen::Matrix4d M = T.matrix();
  std::string s = "[";
  for (int r = 0; r < 4; ++r) {
    const Eigen::RowVector4d row = M.row(r);
    s += (r ? ", " : "") + json_list(row.data(), 4);
  }
  return s + "]";
}

}  // namespace

Trace parse_tasc_recording(const std::string& text, const std::string& source) {
  const CsvTable table = parse_csv(text, source);
  std::array<std::size_t, kColumns> c{};
  for (int k = 0; k < kColumns; ++k) {
    if (!table.has_column(kRecordingColumns[k]))
      throw InputError(source, std::string("header, column '") + kRecordingColumns[k] + "'",
                       "missing column (every frame of a TASC recording has it)");
    c[k] = table.column(kRecordingColumns[k]);
  }
  const bool has_gripper = table.has_column(kGripperColumn);
  Trace tr;
  tr.source = source;
  tr.has_assist = tr.has_mode = tr.has_goal = true;
  std::vector<std::map<std::string, double>> beliefs;
  for (const CsvRecord& row : table.rows) {
    TraceTick t;
    RowPlace at(table, row);
    const auto frame = parse_int(row.fields[c[kFrameId]]);
    if (!frame) throw InputError(source, at(c[kFrameId]), "expected an integer frame id");
    if (!tr.frame_ids.empty() && *frame <= tr.frame_ids.back())
      throw InputError(source, at(c[kFrameId]), "frame ids must increase");
    at.set_frame(*frame);
    const auto time = parse_double(row.fields[c[kTime]]);
    if (!time)
      throw InputError(source, at(c[kTime]),
                       "expected a finite number of seconds, got '" + row.fields[c[kTime]] + "'");
    t.t_s = *time;
    if (!tr.ticks.empty() && !(t.t_s > tr.ticks.back().t_s)) {
      throw InputError(source, at(c[kTime]),
                       "time must increase strictly (previous frame at " +
                           format_double(tr.ticks.back().t_s) + " s)");
    }
    t.mode = row.fields[c[kMode]];
    const std::string& goal = row.fields[c[kGoal]];
    t.goal = (goal == kNoGoal || goal == "null" || goal == "-1") ? "" : goal;
    if (!parse_bool(row.fields[c[kAssisted]], &t.assisted))
      throw InputError(source, at(c[kAssisted]), "expected True/False (or 1/0)");
    const Vector6d u = six_numbers(table, row, at, c[kUserAction]);
    t.user_lin_mps = u.head<3>();
    t.user_rot_radps = u.tail<3>();
    t.assist = six_numbers(table, row, at, c[kAssistAction]);
    const Pose T = parse_pose_cell(table, row, at, c[kEefPose]);
    t.eef_p_world = T.translation();
    t.eef_q_world = quaternion_from_wxyz(quaternion_to_wxyz(Eigen::Quaterniond(T.linear())));
    beliefs.push_back(parse_probabilities(table, row, at, c[kProb], tr.belief_nodes));
    if (has_gripper) {
      const std::size_t g = table.column(kGripperColumn);
      const std::optional<GripperCommand> gripper = gripper_command_from_string(row.fields[g]);
      if (!gripper)
        throw InputError(source, at(g),
                         "expected none, open or close, got '" + row.fields[g] + "'");
      t.gripper = *gripper;
    }
    tr.frame_ids.push_back(*frame);
    tr.ticks.push_back(std::move(t));
  }
  // Goals that are not candidates on a frame (other phase) get p = 0 there.
  for (std::size_t i = 0; i < tr.ticks.size(); ++i) {
    for (const std::string& n : tr.belief_nodes) {
      const auto it = beliefs[i].find(n);
      tr.ticks[i].belief.push_back(it == beliefs[i].end() ? 0.0 : it->second);
    }
  }
  return tr;
}

Trace import_tasc_recording(const std::filesystem::path& path) {
  return parse_tasc_recording(read_text_file(path), path.string());
}

TraceFormat resolve_trace_format(const std::filesystem::path& path, const std::string& format,
                                 const std::string& argument) {
  if (const std::optional<TraceFormat> f = trace_format_from_string(format)) return *f;
  if (format != "auto")
    throw UsageError(argument,
                     "expected auto, " + names_of(kTraceFormatNames) + "; got '" + format + "'");
  const std::string head = read_text_file(path).substr(0, 512);
  return head.find(kRecordingColumns[kFrameId]) != std::string::npos &&
                 head.find(kRecordingColumns[kTime]) != std::string::npos
             ? TraceFormat::kTascRecording
             : TraceFormat::kTasc;
}

Trace read_trace_file(const std::filesystem::path& path, TraceFormat format) {
  return format == TraceFormat::kTascRecording ? import_tasc_recording(path) : read_trace_csv(path);
}

void RecordingFrames::validate(const std::string& source) const {
  if (!is_rigid(world_from_base.matrix(), kFrameRigidTol))
    throw InputError(source, "world_from_base", "not a rigid transform");
  if (!is_rigid(eef_from_tcp.matrix(), kFrameRigidTol))
    throw InputError(source, "eef_from_tcp", "not a rigid transform");
}

Trace tcp_trace_from_recording(const Trace& recording, const RecordingFrames& frames) {
  return change_frames(recording, frames.world_from_base.inverse(Eigen::Isometry),
                       frames.eef_from_tcp);
}

Trace recording_from_tcp_trace(const Trace& trace, const RecordingFrames& frames) {
  return change_frames(trace, frames.world_from_base, frames.eef_from_tcp.inverse(Eigen::Isometry));
}

std::string format_tasc_recording(const Trace& trace, const RecordingFrames& frames) {
  validate_trace(trace, "<trace>");
  frames.validate("<recording frames>");
  const Trace rec = recording_from_tcp_trace(trace, frames);
  std::vector<std::string> header(kRecordingColumns.begin(), kRecordingColumns.end());
  header.push_back(kGripperColumn);
  std::ostringstream out;
  CsvWriter w(out, header);
  for (std::size_t i = 0; i < rec.ticks.size(); ++i) {
    const TraceTick& t = rec.ticks[i];
    w.cell(trace.frame_id(i)).cell(t.t_s);
    w.cell(t.mode).cell(t.goal.empty() ? kNoGoal : t.goal).cell(t.assisted ? kTrue : kFalse);
    Vector6d u;
    u << t.user_lin_mps, t.user_rot_radps;
    w.cell(json_list(u.data(), 6)).cell(json_list(t.assist.data(), 6));
    w.cell(json_pose(t.world_from_eef()));
    std::string prob = "{";
    for (std::size_t n = 0; n < rec.belief_nodes.size(); ++n)
      prob +=
          (n ? ", " : "") + Json(rec.belief_nodes[n]).dump() + ": " + format_double(t.belief[n]);
    w.cell(prob + "}");
    w.cell(to_string(t.gripper));
    w.end_row();
  }
  return out.str();
}

void write_tasc_recording(const Trace& trace, const std::filesystem::path& path,
                          const RecordingFrames& frames) {
  write_file_atomically(path, format_tasc_recording(trace, frames));
}

}  // namespace tasc
