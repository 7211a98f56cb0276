// Importer for the TASC authors' per-frame recording CSV. Cells holding lists and objects are
// JSON and are parsed with nlohmann-json (never evaluated); every problem names the line and the
// column.
#include <algorithm>
#include <cmath>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

namespace {

// Recorded poses come from float32 simulators: allow a looser orthonormality than our own files.
constexpr double kRecordingRigidTol = 1e-5;

Json parse_cell(const CsvTable& table, const CsvRecord& row, std::size_t col, const std::string& expected) {
  const std::string& text = row.fields[col];
  try {
    return parse_json(text, table.source, 16);
  } catch (const InputError& e) {
    throw InputError(table.source, table.where(row, col), "expected " + expected + ", got invalid JSON ('" +
                                                              text.substr(0, 60) + "': " + e.field() + ")");
  } catch (const Json::exception& e) {
    throw InputError(table.source, table.where(row, col), "expected " + expected + ": " + e.what());
  }
}

Vector6d six_numbers(const CsvTable& table, const CsvRecord& row, std::size_t col) {
  const Json j = parse_cell(table, row, col, "a JSON list of 6 numbers");
  if (!j.is_array() || j.size() != 6) {
    throw InputError(table.source, table.where(row, col), "expected a JSON list of 6 numbers");
  }
  Vector6d v;
  for (std::size_t i = 0; i < 6; ++i) {
    if (!j[i].is_number()) throw InputError(table.source, table.where(row, col), "expected a JSON list of 6 numbers");
    v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  }
  if (!v.allFinite()) throw InputError(table.source, table.where(row, col), "non-finite entry");
  return v;
}

bool parse_bool(const std::string& s, bool* out) {
  if (s == "True" || s == "true" || s == "1") *out = true;
  else if (s == "False" || s == "false" || s == "0") *out = false;
  else return false;
  return true;
}

}  // namespace

Trace parse_tasc_recording(const std::string& text, const std::string& source) {
  const CsvTable table = parse_csv(text, source);
  const std::size_t c_frame = table.column("frame_id"), c_time = table.column("time_elapsed"),
                    c_mode = table.column("assistance_mode"), c_goal = table.column("assistance_goal"),
                    c_assisted = table.column("is_assisted"), c_user = table.column("user_action"),
                    c_assist = table.column("assist_action"), c_pose = table.column("eef_pose"),
                    c_prob = table.column("prob_distribution");
  Trace tr;
  tr.source = source;
  tr.has_assist = tr.has_mode = tr.has_goal = true;
  std::vector<std::map<std::string, double>> beliefs;
  long long last_frame = 0;
  for (const CsvRecord& row : table.rows) {
    TraceTick t;
    const auto frame = parse_int(row.fields[c_frame]);
    if (!frame) throw InputError(source, table.where(row, c_frame), "expected an integer frame id");
    if (!tr.ticks.empty() && *frame <= last_frame) {
      throw InputError(source, table.where(row, c_frame), "frame ids must increase");
    }
    last_frame = *frame;
    t.t_s = table.number(row, c_time);
    if (!tr.ticks.empty() && !(t.t_s > tr.ticks.back().t_s)) {
      throw InputError(source, table.where(row, c_time),
                       "time must increase strictly (previous frame at " + format_double(tr.ticks.back().t_s) + " s)");
    }
    t.mode = row.fields[c_mode];
    const std::string& goal = row.fields[c_goal];
    t.goal = (goal == "None" || goal == "null" || goal == "-1") ? "" : goal;
    if (!parse_bool(row.fields[c_assisted], &t.assisted)) {
      throw InputError(source, table.where(row, c_assisted), "expected True/False (or 1/0)");
    }
    const Vector6d u = six_numbers(table, row, c_user);
    t.user_lin_mps = u.head<3>();
    t.user_rot_radps = u.tail<3>();
    t.assist = six_numbers(table, row, c_assist);

    const Json pose = parse_cell(table, row, c_pose, "a JSON 4x4 matrix");
    Eigen::Matrix4d M;
    try {
      M = require_matrix(pose, 4, 4, source, table.where(row, c_pose));
    } catch (const InputError& e) {
      throw InputError(source, table.where(row, c_pose), "expected a JSON 4x4 matrix: " + e.problem());
    }
    const Pose T = pose_from_matrix(M, source, table.where(row, c_pose), kRecordingRigidTol);
    t.eef_p_world = T.translation();
    t.eef_q_world = quaternion_from_wxyz(quaternion_to_wxyz(Eigen::Quaterniond(T.linear())));

    const Json prob = parse_cell(table, row, c_prob, "a JSON object {id: p}");
    if (!prob.is_object()) throw InputError(source, table.where(row, c_prob), "expected a JSON object {id: p}");
    std::map<std::string, double> b;
    for (auto it = prob.begin(); it != prob.end(); ++it) {
      const double p = it.value().is_number() ? it.value().get<double>() : std::nan("");
      if (!(p >= 0.0 && p <= 1.0)) {
        throw InputError(source, table.where(row, c_prob),
                         "probability of '" + it.key() + "' must be a number in [0, 1]");
      }
      if (it.key().empty() || it.key().find_first_of(",\"\n\r") != std::string::npos) {
        throw InputError(source, table.where(row, c_prob), "bad goal id '" + it.key() + "'");
      }
      b[it.key()] = p;
      if (std::find(tr.belief_nodes.begin(), tr.belief_nodes.end(), it.key()) == tr.belief_nodes.end()) {
        tr.belief_nodes.push_back(it.key());
      }
    }
    beliefs.push_back(std::move(b));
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

}  // namespace tasc
