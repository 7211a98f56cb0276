#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

namespace {

constexpr double kUnitTol = 1e-6;  // |‖q‖ - 1| allowed for a stored orientation

const std::vector<std::string> kBase = {"t_s",    "u_x",     "u_y",    "u_z",   "w_x",   "w_y",
                                        "w_z",    "gripper", "events", "eef_x", "eef_y", "eef_z",
                                        "eef_qw", "eef_qx",  "eef_qy", "eef_qz"};
const std::vector<std::string> kQ = {"q1", "q2", "q3", "q4", "q5", "q6", "q7"};
const std::vector<std::string> kAssistW = {"assist_wx", "assist_wy", "assist_wz"};
const std::vector<std::string> kAssistV = {"assist_vx", "assist_vy", "assist_vz"};

bool valid_event(const std::string& e) {
  if (e.empty()) return false;
  return std::all_of(e.begin(), e.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+' ||
           c == '.';
  });
}

std::vector<std::string> split_events(const std::string& cell) {
  std::vector<std::string> out;
  if (cell.empty()) return out;
  std::string cur;
  for (char c : cell) {
    if (c == ';') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string join_events(const std::vector<std::string>& ev) {
  std::string s;
  for (std::size_t i = 0; i < ev.size(); ++i) s += (i ? ";" : "") + ev[i];
  return s;
}

bool valid_node_name(const std::string& n) {
  return !n.empty() && n.find_first_of(",\"\n\r") == std::string::npos;
}

}  // namespace

const char* to_string(GripperCommand g) {
  switch (g) {
    case GripperCommand::kOpen:
      return "open";
    case GripperCommand::kClose:
      return "close";
    case GripperCommand::kNone:
      break;
  }
  return "none";
}

std::optional<GripperCommand> gripper_command_from_string(std::string_view text) {
  for (GripperCommand g : {GripperCommand::kNone, GripperCommand::kOpen, GripperCommand::kClose})
    if (text == to_string(g)) return g;
  return std::nullopt;
}

bool TraceTick::has_user_input() const {
  return (user_lin_mps.array() != 0.0).any() || (user_rot_radps.array() != 0.0).any() ||
         gripper != GripperCommand::kNone;
}

TraceStats trace_stats(const Trace& trace) {
  TraceStats s;
  s.ticks = trace.ticks.size();
  if (trace.ticks.empty()) return s;
  s.duration_s = trace.ticks.back().t_s - trace.ticks.front().t_s;
  for (std::size_t i = 0; i < trace.ticks.size(); ++i) {
    s.inputs += trace.ticks[i].has_user_input();
    if (i > 0)
      s.path_length_m += (trace.ticks[i].eef_p_world - trace.ticks[i - 1].eef_p_world).norm();
  }
  return s;
}

void validate_trace(const Trace& trace, const std::string& src) {
  std::set<std::string> nodes;
  for (const std::string& n : trace.belief_nodes) {
    if (!valid_node_name(n))
      throw InputError(src, "belief_nodes",
                       "node name '" + n + "' is empty or has , \" or a newline");
    if (!nodes.insert(n).second)
      throw InputError(src, "belief_nodes", "node '" + n + "' listed twice");
  }
  if (!trace.frame_ids.empty() && trace.frame_ids.size() != trace.ticks.size())
    throw InputError(src, "frame_ids", "one frame id per tick expected");
  for (std::size_t i = 1; i < trace.frame_ids.size(); ++i)
    if (trace.frame_ids[i] <= trace.frame_ids[i - 1])
      throw InputError(src, "tick " + std::to_string(i) + ", frame_id", "frame ids must increase");
  for (std::size_t i = 0; i < trace.ticks.size(); ++i) {
    const TraceTick& t = trace.ticks[i];
    const std::string at = "tick " + std::to_string(i);
    if (!std::isfinite(t.t_s)) throw InputError(src, at + ", t_s", "expected a finite time");
    if (i > 0 && !(t.t_s > trace.ticks[i - 1].t_s))
      throw InputError(src, at + ", t_s", "time must increase strictly");
    if (!t.user_lin_mps.allFinite() || !t.user_rot_radps.allFinite())
      throw InputError(src, at + ", u/w", "non-finite command");
    if (!t.eef_p_world.allFinite() || !t.eef_q_world.coeffs().allFinite())
      throw InputError(src, at + ", eef", "non-finite pose");
    if (std::abs(t.eef_q_world.norm() - 1.0) > kUnitTol)
      throw InputError(src, at + ", eef_q", "non-unit quaternion");
    for (const std::string& e : t.events)
      if (!valid_event(e))
        throw InputError(src, at + ", events",
                         "event '" + e + "' must be non-empty [A-Za-z0-9_+-.]");
    if (trace.has_q && !t.q_rad.allFinite())
      throw InputError(src, at + ", q", "non-finite joint position");
    if (trace.has_assist && !t.assist.allFinite())
      throw InputError(src, at + ", assist", "non-finite assistance");
    if (t.belief.size() != trace.belief_nodes.size())
      throw InputError(src, at + ", belief", "one value per belief node expected");
    for (double p : t.belief)
      if (!(p >= 0.0 && p <= 1.0))
        throw InputError(src, at + ", belief", "probabilities must be in [0, 1]");
  }
}

namespace {

// The header: every column known, no duplicate, each optional group complete or absent. Sets
// tr's belief nodes and has_* flags; returns whether the assist_vx..vz group is there.
bool read_trace_header(const CsvTable& table, const std::string& source, Trace& tr) {
  std::set<std::string> seen;
  for (const std::string& h : table.header) {
    if (!seen.insert(h).second) throw InputError(source, "column '" + h + "'", "duplicate column");
    const bool known = std::find(kBase.begin(), kBase.end(), h) != kBase.end() ||
                       std::find(kQ.begin(), kQ.end(), h) != kQ.end() ||
                       std::find(kAssistW.begin(), kAssistW.end(), h) != kAssistW.end() ||
                       std::find(kAssistV.begin(), kAssistV.end(), h) != kAssistV.end() ||
                       h == "mode" || h == "assisted" || h == "goal" || h == "true_goal" ||
                       h == "held" || h.rfind("p_", 0) == 0;
    if (!known)
      throw InputError(source, "column '" + h + "'",
                       "unknown column (see docs/formats.md, trial traces)");
    if (h.rfind("p_", 0) == 0) {
      const std::string node = h.substr(2);
      if (!valid_node_name(node))
        throw InputError(source, "column '" + h + "'", "empty belief node name");
      tr.belief_nodes.push_back(node);
    }
  }
  for (const std::string& c : kBase) (void)table.column(c);  // "missing column"
  auto group = [&](const std::vector<std::string>& cols) {
    const std::size_t n = static_cast<std::size_t>(std::count_if(
        cols.begin(), cols.end(), [&](const std::string& c) { return table.has_column(c); }));
    if (n != 0 && n != cols.size()) {
      for (const std::string& c : cols) (void)table.column(c);
    }
    return n == cols.size();
  };
  tr.has_q = group(kQ);
  const bool has_w = group(kAssistW), has_v = group(kAssistV);
  if (has_v && !has_w) (void)table.column("assist_wx");
  tr.has_assist = has_w;
  if (table.has_column("mode") != table.has_column("assisted")) {
    (void)table.column(table.has_column("mode") ? "assisted" : "mode");
  }
  tr.has_mode = table.has_column("mode");
  tr.has_goal = table.has_column("goal");
  tr.has_true_goal = table.has_column("true_goal");
  tr.has_held = table.has_column("held");
  return has_v;
}

// Column indices of a trace table, looked up once.
struct TraceColumns {
  std::vector<std::size_t> base, q, assist_w, assist_v, belief;
  std::size_t mode = 0, assisted = 0, goal = 0, true_goal = 0, held = 0;
};

TraceColumns trace_columns(const CsvTable& table, const Trace& tr, bool has_v) {
  TraceColumns c;
  for (const std::string& n : kBase) c.base.push_back(table.column(n));
  if (tr.has_q)
    for (const std::string& n : kQ) c.q.push_back(table.column(n));
  if (tr.has_assist) {
    for (const std::string& n : kAssistW) c.assist_w.push_back(table.column(n));
    if (has_v)
      for (const std::string& n : kAssistV) c.assist_v.push_back(table.column(n));
  }
  if (tr.has_mode) {
    c.mode = table.column("mode");
    c.assisted = table.column("assisted");
  }
  if (tr.has_goal) c.goal = table.column("goal");
  if (tr.has_true_goal) c.true_goal = table.column("true_goal");
  if (tr.has_held) c.held = table.column("held");
  for (const std::string& n : tr.belief_nodes) c.belief.push_back(table.column("p_" + n));
  return c;
}

// One row as a tick; `previous` is the tick before it (nullptr for the first).
TraceTick parse_trace_row(const CsvTable& table, const CsvRecord& row, const TraceColumns& c,
                          const Trace& tr, const TraceTick* previous, const std::string& source) {
  TraceTick t;
  auto num = [&](std::size_t i) { return table.number(row, i); };
  t.t_s = num(c.base[0]);
  if (previous != nullptr && !(t.t_s > previous->t_s)) {
    throw InputError(
        source, table.where(row, c.base[0]),
        "time must increase strictly (previous tick at " + format_double(previous->t_s) + " s)");
  }
  t.user_lin_mps = Eigen::Vector3d(num(c.base[1]), num(c.base[2]), num(c.base[3]));
  t.user_rot_radps = Eigen::Vector3d(num(c.base[4]), num(c.base[5]), num(c.base[6]));
  const std::optional<GripperCommand> gripper = gripper_command_from_string(row.fields[c.base[7]]);
  if (!gripper) {
    throw InputError(source, table.where(row, c.base[7]),
                     "expected none, open or close, got '" + row.fields[c.base[7]] + "'");
  }
  t.gripper = *gripper;
  t.events = split_events(row.fields[c.base[8]]);
  for (const std::string& e : t.events) {
    if (!valid_event(e)) {
      throw InputError(
          source, table.where(row, c.base[8]),
          "events are ';'-separated names of [A-Za-z0-9_+-.], got '" + row.fields[c.base[8]] + "'");
    }
  }
  t.eef_p_world = Eigen::Vector3d(num(c.base[9]), num(c.base[10]), num(c.base[11]));
  t.eef_q_world =
      Eigen::Quaterniond(num(c.base[12]), num(c.base[13]), num(c.base[14]), num(c.base[15]));
  const double qn = t.eef_q_world.norm();
  if (std::abs(qn - 1.0) > kUnitTol) {
    throw InputError(source, table.where(row, c.base[12]),
                     "eef_qw..eef_qz must be a unit quaternion, norm is " + format_double(qn));
  }
  if (tr.has_q)
    for (int j = 0; j < 7; ++j) t.q_rad(j) = num(c.q[static_cast<std::size_t>(j)]);
  if (tr.has_assist) {
    for (int j = 0; j < 3; ++j) {
      t.assist(3 + j) = num(c.assist_w[static_cast<std::size_t>(j)]);
      if (!c.assist_v.empty()) t.assist(j) = num(c.assist_v[static_cast<std::size_t>(j)]);
    }
  }
  if (tr.has_mode) {
    t.mode = row.fields[c.mode];
    const std::string& a = row.fields[c.assisted];
    if (a != "0" && a != "1")
      throw InputError(source, table.where(row, c.assisted), "expected 0 or 1");
    t.assisted = a == "1";
  }
  if (tr.has_goal) t.goal = row.fields[c.goal];
  if (tr.has_true_goal) t.true_goal = row.fields[c.true_goal];
  if (tr.has_held) t.held = row.fields[c.held];
  for (std::size_t b = 0; b < c.belief.size(); ++b) {
    const double p = num(c.belief[b]);
    if (p < 0.0 || p > 1.0) {
      throw InputError(source, table.where(row, c.belief[b]),
                       "probability must be in [0, 1], got " + format_double(p));
    }
    t.belief.push_back(p);
  }
  return t;
}

}  // namespace

Trace parse_trace_csv(const std::string& text, const std::string& source) {
  const CsvTable table = parse_csv(text, source);
  Trace tr;
  tr.source = source;
  const bool has_v = read_trace_header(table, source, tr);
  const TraceColumns columns = trace_columns(table, tr, has_v);
  for (const CsvRecord& row : table.rows) {
    const TraceTick* previous = tr.ticks.empty() ? nullptr : &tr.ticks.back();
    tr.ticks.push_back(parse_trace_row(table, row, columns, tr, previous, source));
  }
  return tr;
}

Trace read_trace_csv(const std::filesystem::path& path) {
  return parse_trace_csv(read_text_file(path), path.string());
}

std::string format_trace_csv(const Trace& trace) {
  validate_trace(trace, "<trace>");
  std::vector<std::string> header = kBase;
  if (trace.has_q) header.insert(header.end(), kQ.begin(), kQ.end());
  if (trace.has_assist) {
    header.insert(header.end(), kAssistV.begin(), kAssistV.end());
    header.insert(header.end(), kAssistW.begin(), kAssistW.end());
  }
  if (trace.has_mode) {
    header.push_back("mode");
    header.push_back("assisted");
  }
  if (trace.has_goal) header.push_back("goal");
  for (const std::string& n : trace.belief_nodes) header.push_back("p_" + n);
  if (trace.has_true_goal) header.push_back("true_goal");
  if (trace.has_held) header.push_back("held");

  std::ostringstream out;
  CsvWriter w(out, header);
  for (const TraceTick& t : trace.ticks) {
    w.cell(t.t_s);
    for (int j = 0; j < 3; ++j) w.cell(t.user_lin_mps(j));
    for (int j = 0; j < 3; ++j) w.cell(t.user_rot_radps(j));
    w.cell(to_string(t.gripper));
    w.cell(join_events(t.events));
    for (int j = 0; j < 3; ++j) w.cell(t.eef_p_world(j));
    w.cell(t.eef_q_world.w())
        .cell(t.eef_q_world.x())
        .cell(t.eef_q_world.y())
        .cell(t.eef_q_world.z());
    if (trace.has_q)
      for (int j = 0; j < 7; ++j) w.cell(t.q_rad(j));
    if (trace.has_assist)
      for (int j = 0; j < 6; ++j) w.cell(t.assist(j));
    if (trace.has_mode) {
      w.cell(t.mode);
      w.cell(t.assisted ? "1" : "0");
    }
    if (trace.has_goal) w.cell(t.goal);
    for (double p : t.belief) w.cell(p);
    if (trace.has_true_goal) w.cell(t.true_goal);
    if (trace.has_held) w.cell(t.held);
    w.end_row();
  }
  return out.str();
}

void write_trace_csv(const Trace& trace, const std::filesystem::path& path) {
  write_file_atomically(path, format_trace_csv(trace));
}

}  // namespace tasc
