// Readers for grasps exported by a learned planner (GraspNet / AnyGrasp array layout, CSV or
// JSON) and the frame change from their gripper convention (approach = x) to ours (approach = z).
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/grasp/grasp.hpp"

namespace tasc {
namespace {

const std::vector<std::string>& csv_header() {
  static const std::vector<std::string> h = {"score", "width", "height", "depth", "r00",      "r01",
                                             "r02",   "r10",   "r11",    "r12",   "r20",      "r21",
                                             "r22",   "tx",    "ty",     "tz",    "object_id"};
  return h;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

// GraspNet stores the object id as a float (-1 = none); labels from other tools are strings.
std::string object_text(const std::string& raw) {
  std::string t = raw;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.erase(t.begin());
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
  if (const auto v = parse_double(t)) {
    if (std::floor(*v) == *v && std::fabs(*v) < 1e15)
      return std::to_string(static_cast<long long>(*v));
  }
  return t;
}

// Shared checks of one grasp; `at(field)` names the place in the file. Returns false when the row
// is to be dropped (too wide, with drop_too_wide).
bool finish_grasp(GraspCandidate& g, double width, double height, double depth,
                  const Eigen::Matrix3d& R_file, const Eigen::Vector3d& t, bool graspnet_frame,
                  const GraspReadOptions& options, const std::string& source,
                  const std::function<std::string(const std::string&)>& at) {
  if (width < 0.0)
    throw InputError(source, at("width"), "expected a width >= 0 m, got " + format_double(width));
  if (height < 0.0)
    throw InputError(source, at("height"),
                     "expected a height >= 0 m, got " + format_double(height));
  if (depth < 0.0)
    throw InputError(source, at("depth"), "expected a depth >= 0 m, got " + format_double(depth));
  if (!is_rotation(R_file, options.rotation_tolerance)) {
    throw InputError(source, at("rotation"),
                     "expected a rotation matrix (orthonormal, det +1 within " +
                         format_double(options.rotation_tolerance) +
                         "), det = " + format_double(R_file.determinant()));
  }
  if (width > options.max_width_m) {
    if (options.drop_too_wide) return false;
    throw InputError(source, at("width"),
                     "width " + format_double(width) + " m exceeds the Franka Hand opening " +
                         format_double(options.max_width_m) +
                         " m (GraspReadOptions::drop_too_wide skips such rows)");
  }
  Eigen::Matrix3d R = project_to_so3(R_file);
  if (graspnet_frame) R = R * graspnet_from_tasc_rotation();
  Eigen::Vector3d tcp = t;
  if (options.match_fingertip_depth) tcp += (depth - options.tcp_to_fingertip_m) * R.col(2);
  g.world_from_grasp = make_pose(R, tcp);
  g.width_m = width;
  return true;
}

}  // namespace

Eigen::Matrix3d graspnet_from_tasc_rotation() {
  // Columns: our x, y, z expressed in GraspNet's gripper frame: x = -z_gn, y = y_gn, z = x_gn.
  Eigen::Matrix3d M;
  M << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  return M;
}

std::vector<GraspCandidate> transform_grasps(const std::vector<GraspCandidate>& candidates,
                                             const Pose& world_from_file) {
  std::vector<GraspCandidate> out = candidates;
  for (auto& g : out) g.world_from_grasp = world_from_file * g.world_from_grasp;
  return out;
}

std::vector<GraspCandidate> read_grasps_csv(const std::filesystem::path& path,
                                            const GraspReadOptions& options) {
  const std::string source = path.string();
  std::string text = read_text_file(path);
  bool supplied = false;
  // Header-less numeric export (np.savetxt of the 17-column array): supply our header.
  {
    std::size_t start = 0;
    while (start < text.size() && (text[start] == '\n' || text[start] == '\r')) ++start;
    const std::size_t comma = text.find_first_of(",\r\n", start);
    const std::string first =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!first.empty() && parse_double(first, /*allow_non_finite=*/true)) {
      text = join(csv_header()) + "\n" + text;
      supplied = true;
    }
  }
  // With a supplied header the data lines are one further down: line numbers are corrected.
  CsvTable table;
  try {
    table = parse_csv(text, source);
  } catch (const InputError& e) {
    if (!supplied) throw;
    // Re-number "line N" in the message for the header we added.
    const std::string f = e.field();
    if (f.rfind("line ", 0) == 0) {
      if (const auto n = parse_int(f.substr(5)))
        throw InputError(source, "line " + std::to_string(*n - 1), e.problem());
    }
    throw;
  }
  if (table.header != csv_header()) {
    throw InputError(source, "line 1",
                     "expected the header '" + join(csv_header()) + "' (or no header line), got '" +
                         join(table.header) + "'");
  }
  std::vector<GraspCandidate> out;
  out.reserve(table.rows.size());
  for (CsvRecord row : table.rows) {
    if (supplied) --row.line;
    auto num = [&](std::size_t c) { return table.number(row, c); };
    Eigen::Matrix3d R;
    for (int k = 0; k < 9; ++k) R(k / 3, k % 3) = num(4 + static_cast<std::size_t>(k));
    const Eigen::Vector3d t(num(13), num(14), num(15));
    GraspCandidate g;
    g.score = num(0);
    g.object = object_text(row.fields[16]);
    const std::string line = "line " + std::to_string(row.line);
    auto at = [&](const std::string& field) {
      return field == "rotation" ? line + ", columns 'r00'..'r22'"
                                 : line + ", column '" + field + "'";
    };
    if (finish_grasp(g, num(1), num(2), num(3), R, t, /*graspnet_frame=*/true, options, source,
                     at)) {
      out.push_back(std::move(g));
    }
  }
  return out;
}

std::vector<GraspCandidate> read_grasps_json(const std::filesystem::path& path,
                                             const GraspReadOptions& options) {
  const std::string source = path.string();
  const Json root = read_json_file(path);
  if (!root.is_object()) throw InputError(source, "/", "expected an object with a \"grasps\" list");
  bool graspnet_frame = true;
  if (root.contains("frame")) {
    const std::string frame = require_string(root, "frame", source, "");
    if (frame == "graspnet") {
      graspnet_frame = true;
    } else if (frame == "tasc") {
      graspnet_frame = false;
    } else {
      throw InputError(
          source, "/frame",
          "expected \"graspnet\" (approach = x) or \"tasc\" (approach = z), got \"" + frame + "\"");
    }
  }
  const Json& list = require(root, "grasps", source, "");
  if (!list.is_array()) throw InputError(source, "/grasps", "expected a list of grasps");
  std::vector<GraspCandidate> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "/grasps/" + std::to_string(i);
    const Json& e = list[i];
    if (!e.is_object()) throw InputError(source, where, "expected an object");
    auto optional_number = [&](const char* key) {
      return e.contains(key) ? require_number(e, key, source, where) : 0.0;
    };
    GraspCandidate g;
    g.score = require_number(e, "score", source, where);
    const double width = require_number(e, "width", source, where);
    const double height = optional_number("height");
    const double depth = optional_number("depth");
    const Eigen::Matrix3d R =
        require_matrix(require(e, "rotation", source, where), 3, 3, source, where + "/rotation");
    const Eigen::Vector3d t = require_matrix(require(e, "translation", source, where), 3, 1, source,
                                             where + "/translation");
    if (e.contains("object_id")) {
      const Json& id = e["object_id"];
      if (id.is_string()) {
        g.object = id.get<std::string>();
      } else if (id.is_number()) {
        g.object = object_text(format_double(id.get<double>()));
      } else {
        throw InputError(source, where + "/object_id", "expected a number or a string");
      }
    }
    auto at = [&](const std::string& field) { return where + "/" + field; };
    if (finish_grasp(g, width, height, depth, R, t, graspnet_frame, options, source, at))
      out.push_back(std::move(g));
  }
  return out;
}

}  // namespace tasc
