#include "tasc/scene/scene_io.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/scene/constraint_json.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/scene/png_io.hpp"

namespace fs = std::filesystem;

namespace tasc {

namespace {

constexpr const char* kFormatTag = "tasc-scene/1";
constexpr const char* kInMemory = "<scene>";  // source name for errors in a Scene given to write_scene
constexpr double kRigidTol = 1e-6;

// ---- JSON parsing helpers (every failure names the JSON pointer) ------------------------------

void check_keys(const Json& obj, std::initializer_list<const char*> allowed, const std::string& src,
                const std::string& where) {
  if (!obj.is_object()) throw InputError(src, where.empty() ? "/" : where, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw InputError(src, where + "/" + it.key(), "unknown field (expected one of: " + list + ")");
    }
  }
}

long long require_int(const Json& parent, const std::string& key, const std::string& src,
                      const std::string& where) {
  const Json& v = require(parent, key, src, where);
  if (!v.is_number_integer()) throw InputError(src, where + "/" + key, "expected an integer");
  return v.get<long long>();
}

long long as_int(const Json& v, const std::string& src, const std::string& at) {
  if (!v.is_number_integer()) throw InputError(src, at, "expected an integer");
  return v.get<long long>();
}

Eigen::Matrix4d require_matrix4(const Json& v, const std::string& src, const std::string& at) {
  return require_matrix(v, 4, 4, src, at);
}

// Validates rigidity (with the messages of pose_from_matrix) but keeps the entries exactly as
// read, so that write -> load reproduces the pose bit for bit.
Pose exact_pose(const Eigen::Matrix4d& M, const std::string& src, const std::string& at) {
  (void)pose_from_matrix(M, src, at, kRigidTol);
  Pose T = Pose::Identity();
  T.linear() = M.topLeftCorner<3, 3>();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

bool valid_file_stem(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 200) return false;
  for (char c : name) {
    if (c == '/' || c == '\\' || c == '\0' || static_cast<unsigned char>(c) < 0x20) return false;
  }
  return true;
}

// ---- Checks shared by load_scene (source = the file) and write_scene (source = "<scene>") ------

void check_camera(const CameraModel& c, const std::string& src, const std::string& where) {
  if (c.width_px <= 0 || c.width_px > kMaxImageSidePx) {
    throw InputError(src, where + "/width",
                     "expected 1.." + std::to_string(kMaxImageSidePx) + " px, got " + std::to_string(c.width_px));
  }
  if (c.height_px <= 0 || c.height_px > kMaxImageSidePx) {
    throw InputError(src, where + "/height",
                     "expected 1.." + std::to_string(kMaxImageSidePx) + " px, got " + std::to_string(c.height_px));
  }
  const Eigen::Matrix3d& K = c.K;
  if (!K.allFinite()) throw InputError(src, where + "/K", "non-finite entry");
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    throw InputError(src, where + "/K", "focal lengths fx = K[0][0] and fy = K[1][1] must be positive");
  }
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    throw InputError(src, where + "/K", "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
  }
  // Pixel centres are at integer (u, v), so the image spans [-0.5, width - 0.5].
  if (K(0, 2) < -0.5 || K(0, 2) > c.width_px - 0.5 || K(1, 2) < -0.5 || K(1, 2) > c.height_px - 0.5) {
    throw InputError(src, where + "/K",
                     "principal point (" + format_double(K(0, 2)) + ", " + format_double(K(1, 2)) +
                         ") lies outside the " + std::to_string(c.width_px) + " x " +
                         std::to_string(c.height_px) + " image");
  }
  if (!std::isfinite(c.depth_scale) || !(c.depth_scale > 0.0)) {
    throw InputError(src, where + "/depth_scale", "expected a positive number of depth units per metre");
  }
  if (c.world_from_cam && !is_rigid(c.world_from_cam->matrix(), kRigidTol)) {
    (void)pose_from_matrix(c.world_from_cam->matrix(), src, where + "/world_from_cam", kRigidTol);
    throw InputError(src, where + "/world_from_cam", "not a rigid transform");
  }
}

bool valid_role(const std::string& r) {
  return r.empty() || r == "actor" || r == "target" || r == "both" || r == "distractor";
}

void check_hinge(const Hinge& h, const std::string& src, const std::string& at) {
  if (!h.point_object.allFinite()) throw InputError(src, at + "/point_object", "expected 3 finite numbers (m)");
  if (!h.axis_object.allFinite() || std::abs(h.axis_object.norm() - 1.0) > kHingeAxisUnitTolerance)
    throw InputError(src, at + "/axis_object", "expected a unit vector (norm 1 within 1e-6)");
  if (!(std::isfinite(h.lower_rad) && std::isfinite(h.upper_rad) && h.lower_rad <= 0.0 && 0.0 <= h.upper_rad))
    throw InputError(src, at + "/range_rad", "expected [lower, upper] with lower <= 0 <= upper (rad)");
}

void check_truth(const SceneTruth& t, const std::string& src) {
  const std::string g = "/ground_truth";
  if (!std::isfinite(t.table_height_m)) throw InputError(src, g + "/table_height_m", "expected a finite number");
  std::set<std::string> names;
  std::set<int> label_ids;
  for (std::size_t i = 0; i < t.objects.size(); ++i) {
    const ObjectTruth& o = t.objects[i];
    const std::string at = g + "/objects/" + std::to_string(i);
    if (!valid_file_stem(o.name)) {
      throw InputError(src, at + "/name", "expected a non-empty name usable as a file name (no '/')");
    }
    if (!names.insert(o.name).second) throw InputError(src, at + "/name", "duplicate object name '" + o.name + "'");
    if (!is_rigid(o.world_from_object.matrix(), kRigidTol)) {
      (void)pose_from_matrix(o.world_from_object.matrix(), src, at + "/pose", kRigidTol);
      throw InputError(src, at + "/pose", "not a rigid transform");
    }
    if (!o.size_m.allFinite() || (o.size_m.array() < 0.0).any()) {
      throw InputError(src, at + "/size_m", "expected 3 finite non-negative extents (m)");
    }
    for (const auto& [k, v] : o.shape_params) {
      if (!std::isfinite(v)) throw InputError(src, at + "/shape_params/" + k, "expected a finite number");
    }
    if (!valid_role(o.role)) {
      throw InputError(src, at + "/role", "expected actor, target, both or distractor, got '" + o.role + "'");
    }
    if (o.label_id < 0 || o.label_id > 65535) throw InputError(src, at + "/label_id", "expected 0..65535");
    if (o.label_id != 0 && !label_ids.insert(o.label_id).second) {
      throw InputError(src, at + "/label_id", "duplicate label id " + std::to_string(o.label_id));
    }
    if (o.hinge) check_hinge(*o.hinge, src, at + "/hinge");
  }
  for (std::size_t i = 0; i < t.relations.size(); ++i) {
    const RelationTruth& r = t.relations[i];
    const std::string at = g + "/relations/" + std::to_string(i);
    if (!names.count(r.actor)) throw InputError(src, at + "/actor", "unknown object '" + r.actor + "'");
    if (!names.count(r.target)) throw InputError(src, at + "/target", "unknown object '" + r.target + "'");
    if (r.action.empty()) throw InputError(src, at + "/action", "expected a non-empty verb");
    for (std::size_t k = 0; k < r.constraints.size(); ++k) {
      const AxisConstraint& c = r.constraints[k];
      const std::string ck = at + "/constraints/" + std::to_string(k);
      if (c.actor_axis < 0 || c.actor_axis > 2) throw InputError(src, ck + "/0", "axis index must be 0, 1 or 2");
      if (c.target_axis < 0 || c.target_axis > 2) throw InputError(src, ck + "/1", "axis index must be 0, 1 or 2");
      if (c.sign != 1 && c.sign != -1) throw InputError(src, ck + "/2", "sign must be +1 or -1");
    }
  }
  std::set<std::size_t> seen;
  for (std::size_t k = 0; k < t.required.size(); ++k) {
    const std::string at = g + "/required/" + std::to_string(k);
    if (t.required[k] >= t.relations.size()) {
      throw InputError(src, at, "relation index " + std::to_string(t.required[k]) + " out of range (" +
                                    std::to_string(t.relations.size()) + " relations)");
    }
    if (!seen.insert(t.required[k]).second) throw InputError(src, at, "relation listed twice");
  }
}

const ObjectTruth* find_object(const std::optional<SceneTruth>& t, const std::string& name) {
  if (!t) return nullptr;
  for (const ObjectTruth& o : t->objects)
    if (o.name == name) return &o;
  return nullptr;
}

// ---- scene.json -> structs ----------------------------------------------------------------------

CameraModel parse_camera(const Json& j, const std::string& src) {
  const std::string w = "/camera";
  check_keys(j, {"width", "height", "K", "depth_scale", "world_from_cam"}, src, w);
  CameraModel c;
  const long long width = require_int(j, "width", src, w), height = require_int(j, "height", src, w);
  if (width <= 0 || width > kMaxImageSidePx) {
    throw InputError(src, w + "/width", "expected 1.." + std::to_string(kMaxImageSidePx) + " px");
  }
  if (height <= 0 || height > kMaxImageSidePx) {
    throw InputError(src, w + "/height", "expected 1.." + std::to_string(kMaxImageSidePx) + " px");
  }
  c.width_px = static_cast<int>(width);
  c.height_px = static_cast<int>(height);
  c.K = require_matrix(require(j, "K", src, w), 3, 3, src, w + "/K");
  c.depth_scale = require_number(j, "depth_scale", src, w);
  if (j.contains("world_from_cam")) {
    c.world_from_cam = exact_pose(require_matrix4(j["world_from_cam"], src, w + "/world_from_cam"), src,
                                  w + "/world_from_cam");
  }
  check_camera(c, src, w);
  return c;
}

Eigen::Vector3d require_vec3(const Json& v, const std::string& src, const std::string& at) {
  return require_matrix(v, 1, 3, src, at).transpose();
}

SceneTruth parse_truth(const Json& j, const std::string& src) {
  const std::string g = "/ground_truth";
  check_keys(j, {"table_height_m", "objects", "relations", "required", "task"}, src, g);
  SceneTruth t;
  t.table_height_m = require_number(j, "table_height_m", src, g);
  if (j.contains("task")) t.task = require_string(j, "task", src, g);
  const Json& objs = require(j, "objects", src, g);
  if (!objs.is_array()) throw InputError(src, g + "/objects", "expected a list");
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const Json& o = objs[i];
    const std::string at = g + "/objects/" + std::to_string(i);
    check_keys(o, {"name", "category", "pose", "size_m", "shape_params", "role", "label_id", "hinge"}, src, at);
    ObjectTruth ot;
    ot.name = require_string(o, "name", src, at);
    if (o.contains("category")) ot.category = require_string(o, "category", src, at);
    ot.world_from_object = exact_pose(require_matrix4(require(o, "pose", src, at), src, at + "/pose"), src, at + "/pose");
    if (o.contains("size_m")) ot.size_m = require_vec3(o["size_m"], src, at + "/size_m");
    if (o.contains("shape_params")) {
      const Json& sp = o["shape_params"];
      if (!sp.is_object()) throw InputError(src, at + "/shape_params", "expected an object of numbers");
      for (auto it = sp.begin(); it != sp.end(); ++it) {
        ot.shape_params[it.key()] = require_number(sp, it.key(), src, at + "/shape_params");
      }
    }
    if (o.contains("role")) ot.role = require_string(o, "role", src, at);
    if (o.contains("label_id")) {
      const long long id = require_int(o, "label_id", src, at);
      if (id < 0 || id > 65535) throw InputError(src, at + "/label_id", "expected 0..65535");
      ot.label_id = static_cast<int>(id);
    }
    if (o.contains("hinge")) {
      const Json& h = o["hinge"];
      const std::string hat = at + "/hinge";
      check_keys(h, {"point_object", "axis_object", "range_rad"}, src, hat);
      Hinge hinge;
      hinge.point_object = require_vec3(require(h, "point_object", src, hat), src, hat + "/point_object");
      hinge.axis_object = require_vec3(require(h, "axis_object", src, hat), src, hat + "/axis_object");
      const Json& range = require(h, "range_rad", src, hat);
      if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number())
        throw InputError(src, hat + "/range_rad", "expected [lower, upper] (rad)");
      hinge.lower_rad = range[0].get<double>();
      hinge.upper_rad = range[1].get<double>();
      ot.hinge = hinge;
    }
    t.objects.push_back(std::move(ot));
  }
  if (j.contains("relations")) {
    const Json& rels = j["relations"];
    if (!rels.is_array()) throw InputError(src, g + "/relations", "expected a list");
    for (std::size_t i = 0; i < rels.size(); ++i) {
      const Json& r = rels[i];
      const std::string at = g + "/relations/" + std::to_string(i);
      check_keys(r, {"actor", "action", "target", "constraints"}, src, at);
      RelationTruth rt;
      rt.actor = require_string(r, "actor", src, at);
      rt.action = require_string(r, "action", src, at);
      rt.target = require_string(r, "target", src, at);
      if (r.contains("constraints")) rt.constraints = constraints_from_json(r["constraints"], src, at + "/constraints");
      t.relations.push_back(std::move(rt));
    }
  }
  if (j.contains("required")) {
    const Json& req = j["required"];
    if (!req.is_array()) throw InputError(src, g + "/required", "expected a list");
    for (std::size_t k = 0; k < req.size(); ++k) {
      const std::string at = g + "/required/" + std::to_string(k);
      if (req[k].is_object()) {
        check_keys(req[k], {"actor", "action", "target"}, src, at);
        const std::string a = require_string(req[k], "actor", src, at),
                          v = require_string(req[k], "action", src, at),
                          b = require_string(req[k], "target", src, at);
        std::size_t found = t.relations.size();
        for (std::size_t r = 0; r < t.relations.size(); ++r) {
          if (t.relations[r].actor == a && t.relations[r].action == v && t.relations[r].target == b) found = r;
        }
        if (found == t.relations.size()) {
          throw InputError(src, at, "no relation " + a + " -" + v + "-> " + b + " in /ground_truth/relations");
        }
        t.required.push_back(found);
      } else {
        const long long idx = as_int(req[k], src, at);
        if (idx < 0) throw InputError(src, at, "expected a relation index >= 0");
        t.required.push_back(static_cast<std::size_t>(idx));
      }
    }
  }
  check_truth(t, src);
  return t;
}

// "labels": {"1": "mug", ...}: label id (1..65535) -> object name.
std::map<int, std::string> parse_labels(const Json& j, const std::string& src) {
  if (!j.is_object()) throw InputError(src, "/labels", "expected an object {\"<id>\": \"<object>\"}");
  std::map<int, std::string> out;
  std::set<std::string> names;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string at = "/labels/" + it.key();
    const auto id = parse_int(it.key());
    if (!id || *id < 1 || *id > 65535) throw InputError(src, at, "label id must be an integer 1..65535");
    if (!it.value().is_string()) throw InputError(src, at, "expected an object name");
    const std::string name = it.value().get<std::string>();
    if (!valid_file_stem(name)) throw InputError(src, at, "expected a non-empty object name");
    if (!names.insert(name).second) throw InputError(src, at, "object '" + name + "' has two label ids");
    out[static_cast<int>(*id)] = name;
  }
  return out;
}

void check_size(int w, int h, const CameraModel& cam, const std::string& src, const std::string& field,
                const std::string& camera_source) {
  if (w != cam.width_px || h != cam.height_px) {
    throw InputError(src, field,
                     "image is " + std::to_string(w) + " x " + std::to_string(h) + " px, but " +
                         camera_source + " says " + std::to_string(cam.width_px) + " x " +
                         std::to_string(cam.height_px));
  }
}

fs::path folder_name_of(const fs::path& folder) {
  fs::path p = folder;
  if (p.filename().empty()) p = p.parent_path();
  return p.filename();
}

// ---- Scene -> scene.json ------------------------------------------------------------------------

OrderedJson pose_json(const Pose& T) { return to_json(T.matrix()); }

OrderedJson scene_json(const Scene& s, const std::string& id, const std::map<int, std::string>* labels) {
  OrderedJson j;
  j["format"] = kFormatTag;
  j["id"] = id;
  OrderedJson cam;
  cam["width"] = s.camera.width_px;
  cam["height"] = s.camera.height_px;
  cam["K"] = to_json(s.camera.K);
  cam["depth_scale"] = s.camera.depth_scale;
  if (s.camera.world_from_cam) cam["world_from_cam"] = pose_json(*s.camera.world_from_cam);
  j["camera"] = cam;
  if (s.truth) {
    const SceneTruth& t = *s.truth;
    OrderedJson g;
    g["table_height_m"] = t.table_height_m;
    g["task"] = t.task;
    OrderedJson objs = OrderedJson::array();
    for (const ObjectTruth& o : t.objects) {
      OrderedJson oj;
      oj["name"] = o.name;
      oj["category"] = o.category;
      oj["pose"] = pose_json(o.world_from_object);
      oj["size_m"] = to_json_vector(o.size_m);
      OrderedJson sp = OrderedJson::object();
      for (const auto& [k, v] : o.shape_params) sp[k] = v;
      oj["shape_params"] = sp;
      oj["role"] = o.role;
      oj["label_id"] = o.label_id;
      if (o.hinge) {
        OrderedJson hj;
        hj["point_object"] = to_json_vector(o.hinge->point_object);
        hj["axis_object"] = to_json_vector(o.hinge->axis_object);
        hj["range_rad"] = OrderedJson::array({o.hinge->lower_rad, o.hinge->upper_rad});
        oj["hinge"] = hj;
      }
      objs.push_back(oj);
    }
    g["objects"] = objs;
    OrderedJson rels = OrderedJson::array();
    for (const RelationTruth& r : t.relations) {
      OrderedJson rj;
      rj["actor"] = r.actor;
      rj["action"] = r.action;
      rj["target"] = r.target;
      rj["constraints"] = constraints_to_json(r.constraints);
      rels.push_back(rj);
    }
    g["relations"] = rels;
    OrderedJson req = OrderedJson::array();
    for (std::size_t r : t.required) req.push_back(r);
    g["required"] = req;
    j["ground_truth"] = g;
  }
  if (labels) {
    OrderedJson lj = OrderedJson::object();
    for (const auto& [label, name] : *labels) lj[std::to_string(label)] = name;
    j["labels"] = lj;
  }
  if (!s.generator.empty()) {
    OrderedJson gen = OrderedJson::object();
    for (const auto& [k, v] : s.generator) gen[k] = v;
    j["generator"] = gen;
  }
  return j;
}

// Pretty JSON with every list of plain values on one line, so that matrices read as rows.
void dump_compact_lists(const OrderedJson& j, int indent, std::string& out) {
  const auto scalar_list = [](const OrderedJson& a) {
    return a.is_array() && std::all_of(a.begin(), a.end(), [](const OrderedJson& e) { return e.is_primitive(); });
  };
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    out += "{\n";
    std::size_t k = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++k) {
      out += pad + OrderedJson(it.key()).dump() + ": ";
      dump_compact_lists(it.value(), indent + 2, out);
      out += k + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (j.is_array() && !j.empty() && !scalar_list(j)) {
    out += "[\n";
    for (std::size_t k = 0; k < j.size(); ++k) {
      out += pad;
      dump_compact_lists(j[k], indent + 2, out);
      out += k + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else if (j.is_array()) {
    out += "[";
    for (std::size_t k = 0; k < j.size(); ++k) out += (k ? ", " : "") + j[k].dump();
    out += "]";
  } else {
    out += j.dump();
  }
}

void validate_in_memory(const Scene& s) {
  const std::string src = kInMemory;
  check_camera(s.camera, src, "/camera");
  if (s.rgb.width_px != s.camera.width_px || s.rgb.height_px != s.camera.height_px ||
      s.rgb.rgb.size() != 3u * static_cast<std::size_t>(std::max(0, s.rgb.width_px)) *
                              static_cast<std::size_t>(std::max(0, s.rgb.height_px))) {
    throw InputError(src, "rgb", "image size/buffer does not match the camera's " +
                                     std::to_string(s.camera.width_px) + " x " +
                                     std::to_string(s.camera.height_px));
  }
  if (s.depth.width_px != s.camera.width_px || s.depth.height_px != s.camera.height_px ||
      s.depth.raw.size() != static_cast<std::size_t>(std::max(0, s.depth.width_px)) *
                                static_cast<std::size_t>(std::max(0, s.depth.height_px))) {
    throw InputError(src, "depth", "image size/buffer does not match the camera's " +
                                       std::to_string(s.camera.width_px) + " x " +
                                       std::to_string(s.camera.height_px));
  }
  if (s.depth.depth_scale != s.camera.depth_scale) {
    throw InputError(src, "depth.depth_scale", "must equal camera.depth_scale");
  }
  if (s.truth) check_truth(*s.truth, src);
  std::set<std::string> names;
  for (const ObjectMask& m : s.masks) {
    const std::string f = "masks/" + m.object;
    if (!valid_file_stem(m.object)) throw InputError(src, "masks", "mask object name '" + m.object + "' is not a file name");
    if (!names.insert(m.object).second) throw InputError(src, f, "two masks for one object");
    if (s.truth && !find_object(s.truth, m.object)) throw InputError(src, f, "mask of an unknown object");
    if (m.width_px != s.camera.width_px || m.height_px != s.camera.height_px ||
        m.mask.size() != static_cast<std::size_t>(s.camera.width_px) * s.camera.height_px) {
      throw InputError(src, f, "mask size does not match the camera");
    }
    for (std::uint8_t v : m.mask)
      if (v > 1) throw InputError(src, f, "mask values must be 0 or 1");
  }
  for (const auto& [k, v] : s.generator) {
    if (k.empty()) throw InputError(src, "generator", "empty key");
    (void)v;
  }
}

// Removes a temporary folder unless released.
class TempFolderGuard {
 public:
  explicit TempFolderGuard(fs::path p) : path_(std::move(p)) {}
  ~TempFolderGuard() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  void release() { path_.clear(); }
  TempFolderGuard(const TempFolderGuard&) = delete;
  TempFolderGuard& operator=(const TempFolderGuard&) = delete;

 private:
  fs::path path_;
};

}  // namespace

// ---- load_scene ---------------------------------------------------------------------------------

Scene load_scene(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder.string(), "", "scene folder not found");
  const fs::path json_path = folder / "scene.json";
  const std::string src = json_path.string();
  if (fs::exists(json_path, ec) && fs::is_regular_file(json_path, ec) &&
      fs::file_size(json_path, ec) > kMaxSceneJsonBytes) {
    throw InputError(src, "", "larger than " + std::to_string(kMaxSceneJsonBytes >> 20) + " MB");
  }
  const Json j = read_json_file(json_path);
  check_keys(j, {"format", "id", "camera", "ground_truth", "labels", "generator"}, src, "");
  if (j.contains("format") && require_string(j, "format", src, "") != kFormatTag) {
    throw InputError(src, "/format", std::string("expected \"") + kFormatTag + "\"");
  }

  Scene s;
  s.folder = folder;
  s.id = j.contains("id") ? require_string(j, "id", src, "") : folder_name_of(folder).string();
  s.camera = parse_camera(require(j, "camera", src, ""), src);
  if (j.contains("ground_truth")) s.truth = parse_truth(j["ground_truth"], src);
  if (j.contains("generator")) {
    const Json& g = j["generator"];
    if (!g.is_object()) throw InputError(src, "/generator", "expected an object of strings");
    for (auto it = g.begin(); it != g.end(); ++it) s.generator[it.key()] = require_string(g, it.key(), src, "/generator");
  }
  std::optional<std::map<int, std::string>> labels;
  if (j.contains("labels")) labels = parse_labels(j["labels"], src);

  // Images: sizes must agree with the camera.
  const fs::path rgb_path = folder / "rgb.png", depth_path = folder / "depth.png";
  s.rgb = read_png_rgb(rgb_path);
  check_size(s.rgb.width_px, s.rgb.height_px, s.camera, rgb_path.string(), "image size", src);
  s.depth = read_png_depth(depth_path);
  check_size(s.depth.width_px, s.depth.height_px, s.camera, depth_path.string(), "image size", src);
  s.depth.depth_scale = s.camera.depth_scale;

  const fs::path masks_dir = folder / "masks", labels_path = folder / "labels.png";
  const bool have_masks_dir = fs::exists(masks_dir, ec), have_labels_png = fs::exists(labels_path, ec);
  if (have_masks_dir && have_labels_png) {
    throw InputError(folder.string(), "masks", "has both masks/ and labels.png; keep one");
  }
  if (labels && !have_labels_png) throw InputError(src, "/labels", "given, but labels.png is missing");
  if (have_labels_png && !labels) {
    throw InputError(labels_path.string(), "", "labels.png needs the id table \"labels\" in scene.json");
  }
  if (have_masks_dir) {
    if (!fs::is_directory(masks_dir, ec)) throw InputError(masks_dir.string(), "", "expected a folder");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(masks_dir, ec)) files.push_back(e.path());
    if (ec) throw InputError(masks_dir.string(), "", "cannot list: " + ec.message());
    std::sort(files.begin(), files.end());
    for (const fs::path& p : files) {
      if (p.extension() != ".png") throw InputError(p.string(), "", "unexpected file in masks/ (expected <object>.png)");
      const std::string name = p.stem().string();
      if (s.truth && !find_object(s.truth, name)) {
        throw InputError(p.string(), "object", "mask of unknown object '" + name + "' (not in " + src + " /ground_truth/objects)");
      }
      ObjectMask m;
      m.object = name;
      const std::vector<std::uint8_t> raw = read_png_gray8(p, &m.width_px, &m.height_px);
      check_size(m.width_px, m.height_px, s.camera, p.string(), "image size", src);
      m.mask.resize(raw.size());
      for (std::size_t i = 0; i < raw.size(); ++i) m.mask[i] = raw[i] ? 1 : 0;
      s.masks.push_back(std::move(m));
    }
  } else if (labels) {
    for (const auto& [id, name] : *labels) {
      const ObjectTruth* o = find_object(s.truth, name);
      if (s.truth && !o) throw InputError(src, "/labels/" + std::to_string(id), "unknown object '" + name + "'");
      if (o && o->label_id != 0 && o->label_id != id) {
        throw InputError(src, "/labels/" + std::to_string(id),
                         "object '" + name + "' has label_id " + std::to_string(o->label_id) + " in /ground_truth");
      }
    }
    int w = 0, h = 0;
    const std::vector<std::uint16_t> ids = read_png_gray16(labels_path, &w, &h);
    check_size(w, h, s.camera, labels_path.string(), "image size", src);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != 0 && !labels->count(ids[i])) {
        throw InputError(labels_path.string(),
                         "pixel (" + std::to_string(i % static_cast<std::size_t>(w)) + ", " +
                             std::to_string(i / static_cast<std::size_t>(w)) + ")",
                         "unknown label id " + std::to_string(ids[i]) + " (not in scene.json \"labels\")");
      }
    }
    for (const auto& [id, name] : *labels) {
      ObjectMask m;
      m.object = name;
      m.width_px = w;
      m.height_px = h;
      m.mask.resize(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) m.mask[i] = ids[i] == id ? 1 : 0;
      s.masks.push_back(std::move(m));
    }
  }
  std::sort(s.masks.begin(), s.masks.end(),
            [](const ObjectMask& a, const ObjectMask& b) { return a.object < b.object; });
  return s;
}

// ---- write_scene --------------------------------------------------------------------------------

void write_scene(const Scene& scene, const fs::path& folder, const WriteSceneOptions& options) {
  validate_in_memory(scene);
  std::error_code ec;
  const bool exists = fs::exists(folder, ec);
  bool existing_nonempty = false;
  if (exists) {
    if (!fs::is_directory(folder, ec)) throw OutputError(folder.string(), "exists and is not a folder");
    existing_nonempty = !fs::is_empty(folder, ec);
    if (existing_nonempty && !options.overwrite) {
      throw OutputError(folder.string(), "folder exists and is not empty (use the overwrite option)");
    }
  }
  const fs::path target = folder.filename().empty() ? folder.parent_path() : folder;  // drop a trailing '/'
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw OutputError(target.parent_path().string(), "cannot create folder: " + ec.message());
  }

  // Label table (only with write_labels): truth label ids where set, else the smallest free ids.
  std::map<int, std::string> labels;
  std::vector<std::uint16_t> label_image;
  if (options.write_labels && !scene.masks.empty()) {
    std::set<int> used;
    if (scene.truth)
      for (const ObjectTruth& o : scene.truth->objects)
        if (o.label_id) used.insert(o.label_id);
    label_image.assign(scene.masks.front().mask.size(), 0);
    int next = 1;
    for (const ObjectMask& m : scene.masks) {
      const ObjectTruth* o = find_object(scene.truth, m.object);
      int id = o && o->label_id ? o->label_id : 0;
      if (!id) {
        while (used.count(next)) ++next;
        if (next > 65535) throw InputError(kInMemory, "masks", "more than 65535 masks");
        id = next;
        used.insert(id);
      }
      labels[id] = m.object;
      for (std::size_t i = 0; i < m.mask.size(); ++i) {
        if (!m.mask[i]) continue;
        if (label_image[i]) {
          throw InputError(kInMemory, "masks/" + m.object,
                           "overlaps another mask at pixel index " + std::to_string(i) +
                               "; labels.png needs disjoint masks");
        }
        label_image[i] = static_cast<std::uint16_t>(id);
      }
    }
  }

  const fs::path tmp = temporary_sibling(target);
  fs::create_directory(tmp, ec);
  if (ec) throw OutputError(tmp.string(), "cannot create folder: " + ec.message());
  TempFolderGuard guard(tmp);

  const std::string id = scene.id.empty() ? folder_name_of(folder).string() : scene.id;
  std::string text;
  dump_compact_lists(scene_json(scene, id, labels.empty() ? nullptr : &labels), 0, text);
  write_file_atomically(tmp / "scene.json", text + "\n");
  write_png_rgb(tmp / "rgb.png", scene.rgb);
  write_png_gray16(tmp / "depth.png", scene.depth.width_px, scene.depth.height_px, scene.depth.raw);
  if (!labels.empty()) {
    write_png_gray16(tmp / "labels.png", scene.camera.width_px, scene.camera.height_px, label_image);
  } else {
    for (const ObjectMask& m : scene.masks) {
      std::vector<std::uint8_t> px(m.mask.size());
      for (std::size_t i = 0; i < px.size(); ++i) px[i] = m.mask[i] ? 255 : 0;  // visible in viewers
      write_png_gray8(tmp / "masks" / (m.object + ".png"), m.width_px, m.height_px, px);
    }
  }

  // Move into place. An existing folder is moved aside first and deleted only after the rename.
  fs::path backup;
  if (exists) {
    if (existing_nonempty) {
      backup = temporary_sibling(target);
      fs::rename(target, backup, ec);
      if (ec) throw OutputError(target.string(), "cannot move the old folder aside: " + ec.message());
    } else {
      fs::remove(target, ec);
      if (ec) throw OutputError(target.string(), "cannot replace the empty folder: " + ec.message());
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ec2;
    if (!backup.empty()) fs::rename(backup, target, ec2);
    throw OutputError(target.string(), "cannot rename the new folder into place: " + ec.message());
  }
  guard.release();
  if (!backup.empty()) fs::remove_all(backup, ec);
}

// ---- equality -----------------------------------------------------------------------------------

bool scenes_equal(const Scene& a, const Scene& b) {
  auto same_pose = [](const Pose& x, const Pose& y) { return x.matrix() == y.matrix(); };
  const CameraModel &ca = a.camera, &cb = b.camera;
  if (a.id != b.id || ca.width_px != cb.width_px || ca.height_px != cb.height_px || ca.K != cb.K ||
      ca.depth_scale != cb.depth_scale || ca.world_from_cam.has_value() != cb.world_from_cam.has_value()) {
    return false;
  }
  if (ca.world_from_cam && !same_pose(*ca.world_from_cam, *cb.world_from_cam)) return false;
  if (a.rgb.width_px != b.rgb.width_px || a.rgb.height_px != b.rgb.height_px || a.rgb.rgb != b.rgb.rgb) return false;
  if (a.depth.width_px != b.depth.width_px || a.depth.height_px != b.depth.height_px ||
      a.depth.raw != b.depth.raw || a.depth.depth_scale != b.depth.depth_scale) {
    return false;
  }
  if (a.masks.size() != b.masks.size()) return false;
  for (std::size_t i = 0; i < a.masks.size(); ++i) {
    const ObjectMask &x = a.masks[i], &y = b.masks[i];
    if (x.object != y.object || x.width_px != y.width_px || x.height_px != y.height_px || x.mask != y.mask) return false;
  }
  if (a.generator != b.generator || a.truth.has_value() != b.truth.has_value()) return false;
  if (!a.truth) return true;
  const SceneTruth &ta = *a.truth, &tb = *b.truth;
  if (ta.table_height_m != tb.table_height_m || ta.task != tb.task || ta.required != tb.required ||
      ta.objects.size() != tb.objects.size() || ta.relations.size() != tb.relations.size()) {
    return false;
  }
  for (std::size_t i = 0; i < ta.objects.size(); ++i) {
    const ObjectTruth &x = ta.objects[i], &y = tb.objects[i];
    if (x.name != y.name || x.category != y.category || !same_pose(x.world_from_object, y.world_from_object) ||
        x.size_m != y.size_m || x.shape_params != y.shape_params || x.role != y.role || x.label_id != y.label_id) {
      return false;
    }
  }
  for (std::size_t i = 0; i < ta.relations.size(); ++i) {
    const RelationTruth &x = ta.relations[i], &y = tb.relations[i];
    if (x.actor != y.actor || x.action != y.action || x.target != y.target ||
        x.constraints.size() != y.constraints.size()) {
      return false;
    }
    for (std::size_t k = 0; k < x.constraints.size(); ++k) {
      const AxisConstraint &p = x.constraints[k], &q = y.constraints[k];
      if (p.actor_axis != q.actor_axis || p.target_axis != q.target_axis || p.sign != q.sign) return false;
    }
  }
  return true;
}

// ---- camera readers -----------------------------------------------------------------------------

CameraModel read_bop_camera(const fs::path& path, int width_px, int height_px, const std::string& image_id) {
  const std::string src = path.string();
  const Json j = read_json_file(path);
  if (!j.is_object() || j.empty()) throw InputError(src, "/", "expected an object of per-image entries");
  std::string key = image_id;
  if (key.empty()) {
    long long best = 0;
    bool any = false;
    for (auto it = j.begin(); it != j.end(); ++it) {
      const auto n = parse_int(it.key());
      if (n && (!any || *n < best)) {
        best = *n;
        key = it.key();
        any = true;
      }
    }
    if (!any) throw InputError(src, "/", "no numeric image id");
  }
  const std::string w = "/" + key;
  const Json& e = require(j, key, src, "");
  if (!e.is_object()) throw InputError(src, w, "expected an object");
  CameraModel c;
  c.width_px = width_px;
  c.height_px = height_px;
  c.K = require_matrix(require(e, "cam_K", src, w), 3, 3, src, w + "/cam_K");
  const double mm_per_unit = require_number(e, "depth_scale", src, w);
  if (!(mm_per_unit > 0.0)) throw InputError(src, w + "/depth_scale", "expected a positive number of mm per depth unit");
  c.depth_scale = 1000.0 / mm_per_unit;
  const bool has_r = e.contains("cam_R_w2c"), has_t = e.contains("cam_t_w2c");
  if (has_r != has_t) throw InputError(src, w + (has_r ? "/cam_t_w2c" : "/cam_R_w2c"), "cam_R_w2c and cam_t_w2c come together");
  if (has_r) {
    const Eigen::Matrix3d R = require_matrix(e["cam_R_w2c"], 3, 3, src, w + "/cam_R_w2c");
    const Eigen::Vector3d t_mm = require_matrix(e["cam_t_w2c"], 3, 1, src, w + "/cam_t_w2c");
    // BOP stores rotations rounded to a few digits: accept 1e-4 and re-orthonormalise.
    if (!is_rotation(R, 1e-4)) throw InputError(src, w + "/cam_R_w2c", "not a rotation matrix");
    const Pose cam_from_world = make_pose(project_to_so3(R), t_mm / 1000.0);
    c.world_from_cam = cam_from_world.inverse();
  }
  check_camera(c, src, w);
  return c;
}

CameraModel read_plain_intrinsics(const fs::path& path) {
  const std::string src = path.string();
  const Json j = read_json_file(path);
  if (!j.is_object()) throw InputError(src, "/", "expected an object");
  auto one_of = [&](const char* a, const char* b) -> double {
    if (j.contains(a) && j.contains(b)) throw InputError(src, std::string("/") + b, std::string("give only one of ") + a + " and " + b);
    if (j.contains(b)) return require_number(j, b, src, "");
    return require_number(j, a, src, "");
  };
  auto one_of_int = [&](const char* a, const char* b) -> int {
    if (j.contains(a) && j.contains(b)) throw InputError(src, std::string("/") + b, std::string("give only one of ") + a + " and " + b);
    const char* k = j.contains(b) ? b : a;
    const long long v = require_int(j, k, src, "");
    if (v <= 0 || v > kMaxImageSidePx) {
      throw InputError(src, std::string("/") + k, "expected 1.." + std::to_string(kMaxImageSidePx) + " px");
    }
    return static_cast<int>(v);
  };
  CameraModel c;
  c.width_px = one_of_int("width", "img_width");
  c.height_px = one_of_int("height", "img_height");
  c.K = Eigen::Matrix3d::Identity();
  c.K(0, 0) = require_number(j, "fx", src, "");
  c.K(1, 1) = require_number(j, "fy", src, "");
  c.K(0, 2) = one_of("cx", "x_offset");
  c.K(1, 2) = one_of("cy", "y_offset");
  if (j.contains("depth_scale") && j.contains("depth_unit_m")) {
    throw InputError(src, "/depth_unit_m", "give only one of depth_scale and depth_unit_m");
  }
  if (j.contains("depth_scale")) c.depth_scale = require_number(j, "depth_scale", src, "");
  if (j.contains("depth_unit_m")) {
    const double unit = require_number(j, "depth_unit_m", src, "");
    if (!(unit > 0.0)) throw InputError(src, "/depth_unit_m", "expected a positive number of metres per unit");
    c.depth_scale = 1.0 / unit;
  }
  if (j.contains("world_from_cam")) {
    c.world_from_cam = exact_pose(require_matrix4(j["world_from_cam"], src, "/world_from_cam"), src, "/world_from_cam");
  }
  try {
    check_camera(c, src, "");
  } catch (const InputError& e) {
    // check_camera names fields as in scene.json; map them back to this file's keys.
    std::string f = e.field();
    if (f == "/K") f = "/fx, /fy, /cx, /cy";
    throw InputError(src, f, e.problem());
  }
  return c;
}

Scene load_capture(const fs::path& rgb_png, const fs::path& depth_png, const fs::path& intrinsics_json) {
  Scene s;
  s.camera = read_plain_intrinsics(intrinsics_json);
  s.folder = rgb_png.parent_path();
  s.id = rgb_png.stem().string();
  s.rgb = read_png_rgb(rgb_png);
  check_size(s.rgb.width_px, s.rgb.height_px, s.camera, rgb_png.string(), "image size", intrinsics_json.string());
  s.depth = read_png_depth(depth_png);
  check_size(s.depth.width_px, s.depth.height_px, s.camera, depth_png.string(), "image size",
             intrinsics_json.string());
  s.depth.depth_scale = s.camera.depth_scale;
  return s;
}

std::vector<std::filesystem::path> list_dataset_scenes(const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root.string(), "", "dataset folder not found");
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(root, ec); it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) throw InputError(root.string(), "", "cannot list: " + ec.message());
    if (it->is_regular_file() && it->path().filename() == "scene.json") out.push_back(it->path().parent_path());
  }
  if (ec) throw InputError(root.string(), "", "cannot list: " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw InputError(root.string(), "", "no scene folders (with scene.json) inside");
  return out;
}

}  // namespace tasc
