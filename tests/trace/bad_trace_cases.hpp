#pragma once
// Valid small traces (our CSV and the TASC authors' recording CSV) as cell tables, and malformed
// variants made by changing one cell (or one row). Shared by tests/trace (asserts InputError's
// source and field) and tests/cli (asserts `tasc check --trace` exit 3 and one stderr line).
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace tasc::test {

using CellTable = std::vector<std::vector<std::string>>;  // row 0 = header; file line = row + 1

inline std::string to_csv(const CellTable& t) {
  std::string out;
  for (const auto& row : t) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      const std::string& c = row[i];
      std::string q = c;
      if (c.find_first_of(",\"\n") != std::string::npos) {
        q = "\"";
        for (char ch : c) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        q += "\"";
      }
      out += (i ? "," : "") + q;
    }
    out += "\n";
  }
  return out;
}

inline std::size_t column_of(const CellTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t[0].size(); ++i)
    if (t[0][i] == name) return i;
  return t[0].size();  // makes the caller's access fail loudly
}

// Ours: 3 ticks at 20 Hz, belief over mug/plate. Hand-checkable values (see test_trace.cpp).
inline CellTable valid_trace_cells() {
  return {
      {"t_s", "u_x", "u_y", "u_z", "w_x", "w_y", "w_z", "gripper", "events", "eef_x", "eef_y",
       "eef_z", "eef_qw", "eef_qx", "eef_qy", "eef_qz", "goal", "p_mug", "p_plate"},
      {"0", "0", "0", "0", "0", "0", "0", "none", "", "0.3", "0", "0.5", "1", "0", "0", "0", "mug",
       "0.5", "0.5"},
      {"0.05", "0.1", "0", "0", "0", "0", "0", "none", "key_up", "0.3", "0.4", "0.5", "1", "0", "0",
       "0", "mug", "0.6", "0.4"},
      {"0.1", "0", "0", "0", "0", "0", "0.2", "close", "space;key_q", "0.3", "0.4", "1.7", "0", "1",
       "0", "0", "plate", "0.3", "0.7"},
  };
}

// The authors' recording: JSON cells. Frame 1 rotates the EEF by +90 deg about z.
inline CellTable valid_recording_cells() {
  return {
      {"frame_id", "time_elapsed", "assistance_mode", "assistance_goal", "is_assisted",
       "user_action", "assist_action", "eef_pose", "prob_distribution"},
      {"0", "0.0", "grasp", "None", "False", "[0, 0, 0, 0, 0, 0]", "[0, 0, 0, 0, 0, 0]",
       "[[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 1.0], [0, 0, 0, 1]]",
       "{\"2\": 0.25, \"4\": 0.75}"},
      {"1", "0.05", "grasp", "4", "True", "[0.1, 0.0, -0.2, 0, 0, 0.5]",
       "[0, 0, 0, 0.01, 0.02, 0.03]",
       "[[0, -1, 0, 0.503], [1, 0, 0, 0.004], [0, 0, 1, 0.99], [0, 0, 0, 1]]",
       "{\"2\": 0.2, \"4\": 0.8}"},
      {"2", "0.1", "interaction", "5", "True", "[0, 0, 0, 0, 0, 0]", "[0, 0, 0, 0, 0, 0]",
       "[[0, -1, 0, 0.503], [1, 0, 0, 0.004], [0, 0, 1, 0.99], [0, 0, 0, 1]]", "{\"5\": 1.0}"},
  };
}

struct BadTraceCase {
  std::string name;
  bool recording;  // false: our CSV; true: the authors' recording format
  std::function<void(CellTable&)> mutate;
  std::string field;  // expected InputError field
};

inline void PrintTo(const BadTraceCase& c, std::ostream* os) { *os << c.name; }

inline std::vector<BadTraceCase> bad_trace_cases() {
  auto set = [](std::size_t row, std::string col, std::string value) {
    return [=](CellTable& t) { t[row][column_of(t, col)] = value; };
  };
  return {
      {"NaNCommand", false, set(2, "u_x", "nan"), "line 3, column 'u_x'"},
      {"InfPosition", false, set(3, "eef_z", "inf"), "line 4, column 'eef_z'"},
      {"NotANumber", false, set(1, "w_y", "0.1.2"), "line 2, column 'w_y'"},
      {"TimeGoesBack", false, set(3, "t_s", "0.04"), "line 4, column 't_s'"},
      {"TimeRepeats", false, set(2, "t_s", "0"), "line 3, column 't_s'"},
      {"ExtraCell", false, [](CellTable& t) { t[2].push_back("1"); }, "line 3"},
      {"MissingCell", false, [](CellTable& t) { t[1].pop_back(); }, "line 2"},
      {"NonUnitQuaternion", false, set(2, "eef_qw", "0.9"), "line 3, column 'eef_qw'"},
      {"BadGripper", false, set(3, "gripper", "grab"), "line 4, column 'gripper'"},
      {"BadEvents", false, set(2, "events", "key up;;x"), "line 3, column 'events'"},
      {"ProbabilityAboveOne", false, set(1, "p_mug", "1.5"), "line 2, column 'p_mug'"},
      {"MissingColumn", false,
       [](CellTable& t) {
         const std::size_t c = column_of(t, "eef_qz");
         for (auto& row : t) row.erase(row.begin() + static_cast<std::ptrdiff_t>(c));
       },
       "eef_qz"},
      {"UnknownColumn", false,
       [](CellTable& t) {
         t[0].push_back("speed");
         for (std::size_t r = 1; r < t.size(); ++r) t[r].push_back("1");
       },
       "column 'speed'"},
      {"RecTimeGoesBack", true, set(3, "time_elapsed", "0.05"),
       "line 4, frame 2, column 'time_elapsed'"},
      {"RecNaNTime", true, set(2, "time_elapsed", "NaN"), "line 3, frame 1, column 'time_elapsed'"},
      {"RecPythonTuple", true, set(2, "user_action", "(0.1, 0, 0, 0, 0, 0)"),
       "line 3, frame 1, column 'user_action'"},
      {"RecFiveActions", true, set(2, "assist_action", "[0, 0, 0, 0, 0]"),
       "line 3, frame 1, column 'assist_action'"},
      {"RecNaNInJson", true, set(1, "user_action", "[NaN, 0, 0, 0, 0, 0]"),
       "line 2, frame 0, column 'user_action'"},
      {"RecOverflowInJson", true, set(1, "user_action", "[1e999, 0, 0, 0, 0, 0]"),
       "line 2, frame 0, column 'user_action'"},
      {"RecNonRigidPose", true,
       set(3, "eef_pose", "[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
       "line 4, frame 2, column 'eef_pose'"},
      {"RecPoseNot4x4", true, set(3, "eef_pose", "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"),
       "line 4, frame 2, column 'eef_pose'"},
      {"RecPythonDict", true, set(2, "prob_distribution", "{'2': 0.2, '4': 0.8}"),
       "line 3, frame 1, column 'prob_distribution'"},
      {"RecProbabilityNegative", true, set(2, "prob_distribution", "{\"2\": -0.2}"),
       "line 3, frame 1, column 'prob_distribution'"},
      {"RecBadAssistedFlag", true, set(1, "is_assisted", "maybe"),
       "line 2, frame 0, column 'is_assisted'"},
      {"RecFrameIdRepeats", true, set(2, "frame_id", "0"), "line 3, column 'frame_id'"},
      {"RecExtraCell", true, [](CellTable& t) { t[3].push_back("x"); }, "line 4"},
  };
}

}  // namespace tasc::test
