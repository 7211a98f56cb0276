#include "tasc/scene/scene_io.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/scene/constraint_json.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/scene_checks.hpp"

namespace fs = std::filesystem;

namespace tasc {

using namespace scene_detail;

namespace {

constexpr const char* kFormatTag = "tasc-scene/1";

// ---- scene.json -> structs ----------------------------------------------------------------------

CameraModel parse_camera(const Json& j, const std::string& src) {
  const std::string w = "/camera";
  check_keys(j, {"width", "height", "K", "depth_scale", "world_from_cam"}, src, w);
  CameraModel c;
  const long long width = require_int(j, "width", src, w),
                  height = require_int(j, "height", src, w);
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
    c.world_from_cam = exact_pose(require_matrix4(j["world_from_cam"], src, w + "/world_from_cam"),
                                  src, w + "/world_from_cam");
  }
  check_camera(c, src, w);
  return c;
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
    check_keys(o,
               {"name", "category", "pose", "size_m", "shape_params", "role", "label_id", "hinge"},
               src, at);
    ObjectTruth ot;
    ot.name = require_string(o, "name", src, at);
    if (o.contains("category")) ot.category = require_string(o, "category", src, at);
    ot.world_from_object = exact_pose(
        require_matrix4(require(o, "pose", src, at), src, at + "/pose"), src, at + "/pose");
    if (o.contains("size_m")) ot.size_m = require_vec3(o["size_m"], src, at + "/size_m");
    if (o.contains("shape_params")) {
      const Json& sp = o["shape_params"];
      if (!sp.is_object())
        throw InputError(src, at + "/shape_params", "expected an object of numbers");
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
      hinge.point_object =
          require_vec3(require(h, "point_object", src, hat), src, hat + "/point_object");
      hinge.axis_object =
          require_vec3(require(h, "axis_object", src, hat), src, hat + "/axis_object");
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
      if (r.contains("constraints"))
        rt.constraints = constraints_from_json(r["constraints"], src, at + "/constraints");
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
          if (t.relations[r].actor == a && t.relations[r].action == v && t.relations[r].target == b)
            found = r;
        }
        if (found == t.relations.size()) {
          throw InputError(
              src, at, "no relation " + a + " -" + v + "-> " + b + " in /ground_truth/relations");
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
  if (!j.is_object())
    throw InputError(src, "/labels", "expected an object {\"<id>\": \"<object>\"}");
  std::map<int, std::string> out;
  std::set<std::string> names;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string at = "/labels/" + it.key();
    const auto id = parse_int(it.key());
    if (!id || *id < 1 || *id > 65535)
      throw InputError(src, at, "label id must be an integer 1..65535");
    if (!it.value().is_string()) throw InputError(src, at, "expected an object name");
    const std::string name = it.value().get<std::string>();
    if (!valid_file_stem(name)) throw InputError(src, at, "expected a non-empty object name");
    if (!names.insert(name).second)
      throw InputError(src, at, "object '" + name + "' has two label ids");
    out[static_cast<int>(*id)] = name;
  }
  return out;
}

fs::path folder_name_of(const fs::path& folder) {
  fs::path p = folder;
  if (p.filename().empty()) p = p.parent_path();
  return p.filename();
}

// ---- Scene -> scene.json ------------------------------------------------------------------------

OrderedJson pose_json(const Pose& T) { return to_json(T.matrix()); }

OrderedJson scene_json(const Scene& s, const std::string& id,
                       const std::map<int, std::string>* labels) {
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
    return a.is_array() &&
           std::all_of(a.begin(), a.end(), [](const OrderedJson& e) { return e.is_primitive(); });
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

}  // namespace

namespace {

// The masks of a scene folder: masks/<object>.png or labels.png with scene.json's "labels" table
// (never both), each checked against the camera and the truth's objects.
std::vector<ObjectMask> read_scene_masks(const fs::path& folder, const Scene& scene,
                                         const std::optional<std::map<int, std::string>>& labels,
                                         const std::string& src) {
  std::error_code ec;
  const std::optional<SceneTruth>& truth = scene.truth;
  const CameraModel& camera = scene.camera;
  std::vector<ObjectMask> masks;
  const fs::path masks_dir = folder / "masks", labels_path = folder / "labels.png";
  const bool have_masks_dir = fs::exists(masks_dir, ec),
             have_labels_png = fs::exists(labels_path, ec);
  if (have_masks_dir && have_labels_png) {
    throw InputError(folder.string(), "masks", "has both masks/ and labels.png; keep one");
  }
  if (labels && !have_labels_png)
    throw InputError(src, "/labels", "given, but labels.png is missing");
  if (have_labels_png && !labels) {
    throw InputError(labels_path.string(), "",
                     "labels.png needs the id table \"labels\" in scene.json");
  }
  if (have_masks_dir) {
    if (!fs::is_directory(masks_dir, ec))
      throw InputError(masks_dir.string(), "", "expected a folder");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(masks_dir, ec)) files.push_back(e.path());
    if (ec) throw InputError(masks_dir.string(), "", "cannot list: " + ec.message());
    std::sort(files.begin(), files.end());
    for (const fs::path& p : files) {
      if (p.extension() != ".png")
        throw InputError(p.string(), "", "unexpected file in masks/ (expected <object>.png)");
      const std::string name = p.stem().string();
      if (truth && !find_object(truth, name)) {
        throw InputError(
            p.string(), "object",
            "mask of unknown object '" + name + "' (not in " + src + " /ground_truth/objects)");
      }
      ObjectMask m;
      m.object = name;
      const std::vector<std::uint8_t> raw = read_png_gray8(p, &m.width_px, &m.height_px);
      check_size(m.width_px, m.height_px, camera, p.string(), "image size", src);
      m.mask.resize(raw.size());
      for (std::size_t i = 0; i < raw.size(); ++i) m.mask[i] = raw[i] ? 1 : 0;
      masks.push_back(std::move(m));
    }
  } else if (labels) {
    for (const auto& [id, name] : *labels) {
      const ObjectTruth* o = find_object(truth, name);
      if (truth && !o)
        throw InputError(src, "/labels/" + std::to_string(id), "unknown object '" + name + "'");
      if (o && o->label_id != 0 && o->label_id != id) {
        throw InputError(src, "/labels/" + std::to_string(id),
                         "object '" + name + "' has label_id " + std::to_string(o->label_id) +
                             " in /ground_truth");
      }
    }
    int w = 0, h = 0;
    const std::vector<std::uint16_t> ids = read_png_gray16(labels_path, &w, &h);
    check_size(w, h, camera, labels_path.string(), "image size", src);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != 0 && !labels->count(ids[i])) {
        throw InputError(
            labels_path.string(),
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
      masks.push_back(std::move(m));
    }
  }
  return masks;
}

}  // namespace

// ---- load_scene ---------------------------------------------------------------------------------

namespace {

// scene.json of a scene folder, parsed and checked; the labels table is kept for the masks.
struct SceneDescription {
  Scene scene;
  std::optional<std::map<int, std::string>> labels;
  std::string source;  // scene.json's path, for messages
};

SceneDescription read_scene_description(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw InputError(folder.string(), "", "scene folder not found");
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

  SceneDescription d;
  d.source = src;
  Scene& s = d.scene;
  s.folder = folder;
  s.id = j.contains("id") ? require_string(j, "id", src, "") : folder_name_of(folder).string();
  s.camera = parse_camera(require(j, "camera", src, ""), src);
  if (j.contains("ground_truth")) s.truth = parse_truth(j["ground_truth"], src);
  if (j.contains("generator")) {
    const Json& g = j["generator"];
    if (!g.is_object()) throw InputError(src, "/generator", "expected an object of strings");
    for (auto it = g.begin(); it != g.end(); ++it)
      s.generator[it.key()] = require_string(g, it.key(), src, "/generator");
  }
  if (j.contains("labels")) d.labels = parse_labels(j["labels"], src);
  return d;
}

}  // namespace

Scene load_scene(const fs::path& folder) {
  SceneDescription d = read_scene_description(folder);
  Scene& s = d.scene;
  const std::string& src = d.source;
  // Images: sizes must agree with the camera.
  const fs::path rgb_path = folder / "rgb.png", depth_path = folder / "depth.png";
  s.rgb = read_png_rgb(rgb_path);
  check_size(s.rgb.width_px, s.rgb.height_px, s.camera, rgb_path.string(), "image size", src);
  s.depth = read_png_depth(depth_path);
  check_size(s.depth.width_px, s.depth.height_px, s.camera, depth_path.string(), "image size", src);
  s.depth.depth_scale = s.camera.depth_scale;

  s.masks = read_scene_masks(folder, s, d.labels, src);
  std::sort(s.masks.begin(), s.masks.end(),
            [](const ObjectMask& a, const ObjectMask& b) { return a.object < b.object; });
  return std::move(d.scene);
}

Scene load_scene_description(const fs::path& folder) {
  return std::move(read_scene_description(folder).scene);
}

bool scene_has_images(const Scene& scene) { return scene.rgb.width_px > 0; }

// ---- write_scene --------------------------------------------------------------------------------

namespace {

// Label table and image for labels.png: truth label ids where set, else the smallest free ids.
struct LabelImage {
  std::map<int, std::string> labels;  // id -> object
  std::vector<std::uint16_t> ids;     // row-major, 0 = no object
};

LabelImage label_image_of(const Scene& scene) {
  LabelImage out;
  std::set<int> used;
  if (scene.truth)
    for (const ObjectTruth& o : scene.truth->objects)
      if (o.label_id) used.insert(o.label_id);
  out.ids.assign(scene.masks.front().mask.size(), 0);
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
    out.labels[id] = m.object;
    for (std::size_t i = 0; i < m.mask.size(); ++i) {
      if (!m.mask[i]) continue;
      if (out.ids[i]) {
        throw InputError(kInMemory, "masks/" + m.object,
                         "overlaps another mask at pixel index " + std::to_string(i) +
                             "; labels.png needs disjoint masks");
      }
      out.ids[i] = static_cast<std::uint16_t>(id);
    }
  }
  return out;
}

// Every file of the scene folder, written into `dir` (the staging folder).
void write_scene_files(const Scene& scene, const std::string& id, const LabelImage& labels,
                       const fs::path& dir) {
  std::string text;
  dump_compact_lists(scene_json(scene, id, labels.labels.empty() ? nullptr : &labels.labels), 0,
                     text);
  write_file_atomically(dir / "scene.json", text + "\n");
  write_png_rgb(dir / "rgb.png", scene.rgb);
  write_png_gray16(dir / "depth.png", scene.depth.width_px, scene.depth.height_px, scene.depth.raw);
  if (!labels.labels.empty()) {
    write_png_gray16(dir / "labels.png", scene.camera.width_px, scene.camera.height_px, labels.ids);
    return;
  }
  for (const ObjectMask& m : scene.masks) {
    std::vector<std::uint8_t> px(m.mask.size());
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = m.mask[i] ? 255 : 0;  // visible in viewers
    write_png_gray8(dir / "masks" / (m.object + ".png"), m.width_px, m.height_px, px);
  }
}

}  // namespace

void write_scene(const Scene& scene, const fs::path& folder, const WriteSceneOptions& options) {
  validate_in_memory(scene);
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw OutputError(folder.string(), "exists and is not a folder");
  const LabelImage labels =
      options.write_labels && !scene.masks.empty() ? label_image_of(scene) : LabelImage{};
  const fs::path target =
      folder.filename().empty() ? folder.parent_path() : folder;  // drop a trailing '/'
  StagingFolder staging(target, options.overwrite);
  write_scene_files(scene, scene.id.empty() ? folder_name_of(folder).string() : scene.id, labels,
                    staging.path());
  staging.commit();
}

// ---- equality -----------------------------------------------------------------------------------

bool scenes_equal(const Scene& a, const Scene& b) {
  auto same_pose = [](const Pose& x, const Pose& y) { return x.matrix() == y.matrix(); };
  const CameraModel &ca = a.camera, &cb = b.camera;
  if (a.id != b.id || ca.width_px != cb.width_px || ca.height_px != cb.height_px || ca.K != cb.K ||
      ca.depth_scale != cb.depth_scale ||
      ca.world_from_cam.has_value() != cb.world_from_cam.has_value()) {
    return false;
  }
  if (ca.world_from_cam && !same_pose(*ca.world_from_cam, *cb.world_from_cam)) return false;
  if (a.rgb.width_px != b.rgb.width_px || a.rgb.height_px != b.rgb.height_px ||
      a.rgb.rgb != b.rgb.rgb)
    return false;
  if (a.depth.width_px != b.depth.width_px || a.depth.height_px != b.depth.height_px ||
      a.depth.raw != b.depth.raw || a.depth.depth_scale != b.depth.depth_scale) {
    return false;
  }
  if (a.masks.size() != b.masks.size()) return false;
  for (std::size_t i = 0; i < a.masks.size(); ++i) {
    const ObjectMask &x = a.masks[i], &y = b.masks[i];
    if (x.object != y.object || x.width_px != y.width_px || x.height_px != y.height_px ||
        x.mask != y.mask)
      return false;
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
    if (x.name != y.name || x.category != y.category ||
        !same_pose(x.world_from_object, y.world_from_object) || x.size_m != y.size_m ||
        x.shape_params != y.shape_params || x.role != y.role || x.label_id != y.label_id) {
      return false;
    }
    if (x.hinge.has_value() != y.hinge.has_value()) return false;
    if (x.hinge &&
        (x.hinge->point_object != y.hinge->point_object ||
         x.hinge->axis_object != y.hinge->axis_object || x.hinge->lower_rad != y.hinge->lower_rad ||
         x.hinge->upper_rad != y.hinge->upper_rad))
      return false;
  }
  for (std::size_t i = 0; i < ta.relations.size(); ++i) {
    const RelationTruth &x = ta.relations[i], &y = tb.relations[i];
    if (x.actor != y.actor || x.action != y.action || x.target != y.target ||
        x.constraints.size() != y.constraints.size()) {
      return false;
    }
    for (std::size_t k = 0; k < x.constraints.size(); ++k) {
      const AxisConstraint &p = x.constraints[k], &q = y.constraints[k];
      if (p.actor_axis != q.actor_axis || p.target_axis != q.target_axis || p.sign != q.sign)
        return false;
    }
  }
  return true;
}

std::vector<std::filesystem::path> list_dataset_scenes(const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root.string(), "", "dataset folder not found");
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) throw InputError(root.string(), "", "cannot list: " + ec.message());
    if (it->is_regular_file() && it->path().filename() == "scene.json")
      out.push_back(it->path().parent_path());
  }
  if (ec) throw InputError(root.string(), "", "cannot list: " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw InputError(root.string(), "", "no scene folders (with scene.json) inside");
  return out;
}

}  // namespace tasc
