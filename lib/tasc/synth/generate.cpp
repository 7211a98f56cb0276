#include "tasc/synth/generate.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/version.hpp"

namespace tasc {

const std::vector<RelationRule>& relation_rules() {
  // The TASC authors' simulation graph, plus "lying flat" ([[2,2,1]]: the actor's up axis along
  // the target's up axis) for the place relations they left without a constraint, plus relations
  // for the distractors (docs/synth.md).
  static const std::vector<RelationRule> rules = {
      {"hammer", "hit", "peg_block", {{1, 2, -1}}},
      {"hammer", "place", "plate", {{2, 2, 1}}},
      {"banana", "place", "plate", {{2, 2, 1}}},
      {"marker", "insert", "mug", {{0, 2, 1}}},
      {"mug", "place", "plate", {{2, 2, 1}}},
      {"can", "place", "bowl", {{2, 2, 1}}},
      {"box", "place", "scale", {{2, 2, 1}}},
      {"banana", "place", "scale", {{2, 2, 1}}},
      {"bottle", "pour", "cup", {{2, 2, -1}}},
      {"tube", "insert", "cup", {{0, 2, 1}}},
      // The real-robot tasks (not drawn by --n-objects: kDrawnRelationRules).
      {"orange", "place", "scale", {{2, 2, 1}}},
      {"tube", "insert", "mug", {{0, 2, 1}}},
      {"drawer", "open", "cabinet", {}},
  };
  return rules;
}

const std::vector<SynthTask>& synth_tasks() {
  static const std::vector<std::string> sim = {"plate",  "peg_block", "banana",
                                               "hammer", "mug",       "marker"};
  static const std::vector<SynthTask> tasks = {
      {"banana-plate", sim, {{"banana", "plate"}}},
      {"marker-mug", sim, {{"marker", "mug"}}},
      {"hammer-peg", sim, {{"hammer", "peg_block"}}},
      {"scale-fruits",
       {"scale", "banana", "orange", "bowl", "can", "cup", "box"},
       {{"banana", "scale"}, {"orange", "scale"}}},
      {"insert-tube", {"mug", "tube", "bottle", "box"}, {{"tube", "mug"}}},
      {"open-drawer", {"cabinet", "drawer", "can", "bottle"}, {{"drawer", "cabinet"}}},
  };
  return tasks;
}

const SynthTask* find_synth_task(const std::string& name) {
  for (const SynthTask& t : synth_tasks())
    if (t.name == name) return &t;
  return nullptr;
}

std::string synth_task_names() {
  std::string s;
  for (const SynthTask& t : synth_tasks()) s += (s.empty() ? "" : ", ") + t.name;
  return s;
}

namespace {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// Objects (categories) of the scene, and the rule index that must be the required relation
// (-1: pick one of the present relations).
struct Selection {
  std::vector<std::string> categories;
  std::vector<int> required_rules;  // empty: pick one of the present relations
};

Selection select_objects(const SynthOptions& o, Rng rng) {
  const int modes =
      (o.task.empty() ? 0 : 1) + (o.objects.empty() ? 0 : 1) + (o.n_objects != 0 ? 1 : 0);
  if (modes != 1) throw UsageError("--task/--objects/--n-objects", "give exactly one of them");
  Selection sel;
  const auto& rules = relation_rules();
  if (!o.task.empty()) {
    const SynthTask* task = find_synth_task(o.task);
    if (task == nullptr)
      throw UsageError("--task",
                       "expected one of " + synth_task_names() + ", got '" + o.task + "'");
    sel.categories = task->objects;
    for (const auto& [actor, target] : task->required)
      for (std::size_t r = 0; r < rules.size(); ++r)
        if (rules[r].actor == actor && rules[r].target == target)
          sel.required_rules.push_back(static_cast<int>(r));
    return sel;
  }
  if (!o.objects.empty()) {
    for (const auto& c : o.objects)
      if (!is_object_category(c))
        throw UsageError("--objects", "unknown category '" + c +
                                          "' (known: " + join(object_categories(), ", ") + ")");
    sel.categories = o.objects;
    return sel;
  }
  const auto& drawn = drawn_object_categories();
  const int total = static_cast<int>(drawn.size());
  if (o.n_objects < 2 || o.n_objects > total)
    throw UsageError("--n-objects", "expected a count in [2, " + std::to_string(total) + "], got " +
                                        std::to_string(o.n_objects));
  // One related pair first, then distinct other categories (a seeded Fisher-Yates shuffle).
  const int r =
      static_cast<int>(rng.uniform_int(0, static_cast<std::int64_t>(kDrawnRelationRules) - 1));
  sel.required_rules = {r};
  std::set<std::string> chosen = {rules[r].actor, rules[r].target};
  std::vector<std::string> rest;
  for (const auto& c : drawn)
    if (!chosen.count(c)) rest.push_back(c);
  for (std::size_t i = rest.size(); i > 1; --i)
    std::swap(rest[i - 1],
              rest[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(i) - 1))]);
  for (int i = 0; i < o.n_objects - 2; ++i) chosen.insert(rest[i]);
  for (const auto& c : drawn)  // library order, so the list reads the same always
    if (chosen.count(c)) sel.categories.push_back(c);
  return sel;
}

// Poses of every object: mounted parts (a drawer front) sit on their body, which stands facing
// the robot (its front toward the base, yaw seeded within +-kMountedYawJitter_rad) at a seeded
// place at the back of the region; the free objects are placed around it, keeping off the body,
// the part and the space the part sweeps when it opens.
constexpr double kMountedYawJitter_rad = 0.15;

std::vector<Pose> place_scene_objects(const std::vector<ObjectInstance>& instances,
                                      const PlacementOptions& options, Rng& rng) {
  int body = -1, part = -1;
  for (std::size_t i = 0; i < instances.size(); ++i)
    if (!mounted_on(instances[i].category).empty()) {
      part = static_cast<int>(i);
      for (std::size_t j = 0; j < instances.size(); ++j)
        if (instances[j].category == mounted_on(instances[i].category)) body = static_cast<int>(j);
      if (body < 0)
        throw InputError("placement", instances[i].category,
                         "a " + instances[i].category + " is mounted on a " +
                             mounted_on(instances[i].category) + ": add one to the scene");
    }
  if (part < 0) return place_objects(instances, options, rng);
  const ObjectInstance& b = instances[static_cast<std::size_t>(body)];
  const ObjectInstance& p = instances[static_cast<std::size_t>(part)];
  const Pose body_from_part = *mount_pose(b, p);
  // Front toward the robot: the body's -y axis along world -x (yaw -pi/2), the front face at the
  // back half of the region.
  const double yaw = -kPi / 2.0 + rng.uniform(-kMountedYawJitter_rad, kMountedYawJitter_rad);
  const double x =
      rng.uniform(0.5 * (options.x_min_m + options.x_max_m), options.x_max_m) + b.size_m.y() / 2.0;
  const double y = rng.uniform(0.5 * options.y_min_m, 0.5 * options.y_max_m);
  const Pose world_from_body =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(x, y, options.table_height_m + b.size_m.z() / 2.0));
  // Keep-out: the body and, in front of it, the part's depth and its swing (its width).
  const double front = p.size_m.y() + p.size_m.x();
  const Pose world_from_keep_out =
      world_from_body *
      make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, -front / 2.0, 0.0));
  PlacementOptions free_options = options;
  free_options.keep_out.push_back(
      {world_from_keep_out.translation().head<2>(), yaw,
       Eigen::Vector2d(std::max(b.size_m.x(), p.size_m.x()) / 2.0, (b.size_m.y() + front) / 2.0)});
  std::vector<ObjectInstance> free;
  std::vector<std::size_t> free_index;
  for (std::size_t i = 0; i < instances.size(); ++i)
    if (static_cast<int>(i) != body && static_cast<int>(i) != part) {
      free.push_back(instances[i]);
      free_index.push_back(i);
    }
  std::vector<Pose> poses(instances.size(), Pose::Identity());
  const std::vector<Pose> free_poses = place_objects(free, free_options, rng);
  for (std::size_t k = 0; k < free.size(); ++k) poses[free_index[k]] = free_poses[k];
  poses[static_cast<std::size_t>(body)] = world_from_body;
  poses[static_cast<std::size_t>(part)] = world_from_body * body_from_part;
  return poses;
}

// The problem with a table description, or "" when it is usable.
std::string table_problem(const TableOptions& t) {
  for (double v :
       {t.x_min_m, t.x_max_m, t.y_min_m, t.y_max_m, t.thickness_m, t.floor_below_table_m})
    if (!std::isfinite(v)) return "expected finite numbers";
  if (!(t.x_min_m < t.x_max_m && t.y_min_m < t.y_max_m))
    return "expected x_min < x_max and y_min < y_max";
  if (t.thickness_m < 0.0) return "expected a thickness >= 0";
  if (!(t.floor_below_table_m > t.thickness_m))
    return "expected the floor below the table's underside";
  return "";
}

std::string table_arguments(const TableOptions& t) {
  const TableOptions d;
  std::string s;
  if (t.x_min_m != d.x_min_m || t.x_max_m != d.x_max_m || t.y_min_m != d.y_min_m ||
      t.y_max_m != d.y_max_m)
    s += " --table " + format_double(t.x_min_m) + "," + format_double(t.x_max_m) + "," +
         format_double(t.y_min_m) + "," + format_double(t.y_max_m);
  if (t.thickness_m != d.thickness_m) s += " --table-thickness " + format_double(t.thickness_m);
  if (t.floor_below_table_m != d.floor_below_table_m)
    s += " --floor-below " + format_double(t.floor_below_table_m);
  if (t.floor != d.floor) s += " --floor " + to_string(t.floor);
  return s;
}

std::vector<Pose> place(const SynthOptions& o, const std::vector<ObjectInstance>& instances,
                        const std::vector<SceneObject>& named, Rng& rng) {
  if (const std::string p = table_problem(o.table); !p.empty()) throw UsageError("--table", p);
  if (o.layout == SynthLayout::clutter) {
    std::vector<std::string> names;
    for (const SceneObject& so : named) names.push_back(so.name);
    return place_clutter(instances, names, o.placement, o.table, o.clutter, rng);
  }
  if (!o.clutter.stacked.empty() || !o.clutter.nested.empty() || o.clutter.touching != 0.0)
    throw UsageError("--stack/--nest/--touching", "need --layout clutter");
  std::vector<Pose> poses = place_scene_objects(instances, o.placement, rng);
  if (!(o.table == TableOptions{}))  // a smaller table: every footprint must stand on it
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Footprint f = footprint_of(instances[i], poses[i]);
      const double r = f.half_extents_m.norm();
      if (f.centre_m.x() - r < o.table.x_min_m || f.centre_m.x() + r > o.table.x_max_m ||
          f.centre_m.y() - r < o.table.y_min_m || f.centre_m.y() + r > o.table.y_max_m)
        throw InputError("placement", instances[i].category,
                         "placed off the table (" + table_arguments(o.table) +
                             "); use --layout clutter, which keeps "
                             "objects on the table");
    }
  return poses;
}

}  // namespace

std::string to_string(SynthLayout layout) {
  return layout == SynthLayout::clutter ? "clutter" : "apart";
}

SynthLayout synth_layout_from_string(const std::string& text, const std::string& field) {
  if (text == "apart") return SynthLayout::apart;
  if (text == "clutter") return SynthLayout::clutter;
  throw UsageError(field, "expected 'apart' or 'clutter', got '" + text + "'");
}

std::string synth_arguments(const SynthOptions& o) {
  std::string s = "--seed " + std::to_string(o.seed);
  if (!o.task.empty()) s += " --task " + o.task;
  if (!o.objects.empty()) s += " --objects " + join(o.objects, ",");
  if (o.n_objects != 0) s += " --n-objects " + std::to_string(o.n_objects);
  s += " --camera " + o.camera.view + " --width " + std::to_string(o.camera.width_px) +
       " --height " + std::to_string(o.camera.height_px);
  if (!o.noise.enabled) s += " --no-noise";
  s += table_arguments(o.table);
  if (o.layout != SynthLayout::apart) s += " --layout " + to_string(o.layout);
  if (o.clutter.touching != 0.0) s += " --touching " + format_double(o.clutter.touching);
  for (const ClutterPair& p : o.clutter.stacked) s += " --stack " + p.child + "/" + p.parent;
  for (const ClutterPair& p : o.clutter.nested) s += " --nest " + p.child + "/" + p.parent;
  return s;
}

namespace {

// The selected objects as instances with names ("can" or, when repeated, "can_1", "can_2"),
// shapes drawn from root.fork(100 + i), placed with root.fork(2).
std::vector<SceneObject> instantiate_objects(const SynthOptions& options, const Selection& sel,
                                             const Rng& root) {
  std::map<std::string, int> count, seen;
  for (const auto& c : sel.categories) ++count[c];
  std::vector<SceneObject> objects;
  std::vector<ObjectInstance> instances;
  for (std::size_t i = 0; i < sel.categories.size(); ++i) {
    const std::string& c = sel.categories[i];
    Rng shape_rng = root.fork(100 + i);
    instances.push_back(make_object(c, shape_rng));
    SceneObject so;
    so.name = count[c] > 1 ? c + "_" + std::to_string(++seen[c]) : c;
    objects.push_back(so);
  }
  Rng place_rng = root.fork(2);
  const std::vector<Pose> poses = place(options, instances, objects, place_rng);
  for (std::size_t i = 0; i < instances.size(); ++i) {
    objects[i].object = std::move(instances[i]);
    objects[i].world_from_object = poses[i];
  }
  return objects;
}

// One relation per present (actor, target) instance pair of each rule, in rule order; each
// relation's rule index in rule_of_relation.
void add_relations(const SynthOptions& options, const std::vector<SceneObject>& objects,
                   SceneTruth& truth, std::vector<int>& rule_of_relation) {
  const auto& rules = relation_rules();
  // The real-robot rules (past kDrawnRelationRules) hold in task scenes only, so that scenes of
  // --n-objects and --objects (the robustness dataset) keep the relations they always had.
  const std::size_t n_rules = options.task.empty() ? kDrawnRelationRules : rules.size();
  for (std::size_t r = 0; r < n_rules; ++r)
    for (const auto& a : objects)
      for (const auto& b : objects)
        if (a.object.category == rules[r].actor && b.object.category == rules[r].target) {
          truth.relations.push_back({a.name, rules[r].action, b.name, rules[r].constraints});
          rule_of_relation.push_back(static_cast<int>(r));
        }
}

// The ground truth: objects, their relations and roles, and the required relation (the selection's
// rules, else one drawn with root.fork(4)).
SceneTruth scene_truth(const SynthOptions& options, const Selection& sel,
                       const std::vector<SceneObject>& objects, const Rng& root,
                       const std::string& scene_id) {
  SceneTruth truth;
  truth.table_height_m = options.placement.table_height_m;
  truth.task = options.task;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& so = objects[i];
    ObjectTruth t;
    t.name = so.name;
    t.category = so.object.category;
    t.world_from_object = so.world_from_object;
    t.size_m = so.object.size_m;
    t.shape_params = so.object.shape_params;
    t.label_id = static_cast<int>(i) + 1;
    t.hinge = so.object.hinge;
    truth.objects.push_back(t);
  }
  std::vector<int> rule_of_relation;
  add_relations(options, objects, truth, rule_of_relation);
  // Roles from the relations actually present in this scene.
  for (ObjectTruth& t : truth.objects) {
    bool acts = false, receives = false;
    for (const auto& rel : truth.relations) {
      acts = acts || rel.actor == t.name;
      receives = receives || rel.target == t.name;
    }
    t.role = acts && receives ? "both" : acts ? "actor" : receives ? "target" : "distractor";
  }
  if (!sel.required_rules.empty()) {
    for (const int rule : sel.required_rules)
      for (std::size_t k = 0; k < truth.relations.size(); ++k)
        if (rule_of_relation[k] == rule) {
          truth.required.push_back(k);
          break;
        }
  } else if (!truth.relations.empty()) {
    Rng pick = root.fork(4);
    truth.required.push_back(static_cast<std::size_t>(
        pick.uniform_int(0, static_cast<std::int64_t>(truth.relations.size()) - 1)));
  } else {
    spdlog::warn("synth: scene '{}' has no related pair of objects, so no required relation",
                 scene_id);
  }
  return truth;
}

// One mask per object from the label image (label i + 1 = object i), sorted by object name (the
// Scene contract).
std::vector<ObjectMask> masks_from_labels(const std::vector<SceneObject>& objects,
                                          const std::vector<std::uint16_t>& labels,
                                          const CameraModel& camera) {
  std::vector<ObjectMask> masks;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    ObjectMask m;
    m.object = objects[i].name;
    m.width_px = camera.width_px;
    m.height_px = camera.height_px;
    m.mask.resize(labels.size());
    for (std::size_t p = 0; p < labels.size(); ++p) m.mask[p] = labels[p] == i + 1 ? 1 : 0;
    masks.push_back(std::move(m));
  }
  std::sort(masks.begin(), masks.end(),
            [](const ObjectMask& a, const ObjectMask& b) { return a.object < b.object; });
  return masks;
}

}  // namespace

GeneratedScene generate_synthetic_scene(const SynthOptions& options, const std::string& scene_id) {
  const Rng root(options.seed);
  const Selection sel = select_objects(options, root.fork(1));
  const CameraModel camera = make_synth_camera(options.camera);
  GeneratedScene out;
  out.objects = instantiate_objects(options, sel, root);

  RenderOptions render_options;
  render_options.threads = options.threads;
  render_options.table_height_m = options.placement.table_height_m;
  render_options.table = options.table;
  RenderedView view = render_view(out.objects, camera, render_options);
  apply_depth_noise(view.depth_m, camera.width_px, camera.height_px, options.noise,
                    root.fork(3).next_u64(), options.threads);

  Scene& scene = out.scene;
  scene.id = scene_id;
  scene.camera = camera;
  scene.rgb = std::move(view.rgb);
  scene.depth = quantize_depth(view.depth_m, camera.width_px, camera.height_px, camera.depth_scale,
                               options.noise.max_range_m);
  scene.truth = scene_truth(options, sel, out.objects, root, scene_id);
  scene.masks = masks_from_labels(out.objects, view.labels, camera);
  scene.generator = {{"tool", "tasc synth"},
                     {"version", version()},
                     {"git_revision", git_revision()},
                     {"seed", std::to_string(options.seed)},
                     {"arguments", synth_arguments(options)}};
  return out;
}

// ---- Manifests --------------------------------------------------------------------------------

namespace {

void apply_view_fields(const Json& j, SynthOptions& o, const std::string& src,
                       const std::string& where) {
  if (j.contains("camera")) o.camera.view = require_string(j, "camera", src, where);
  auto int_field = [&](const char* key, int lo, int hi, int& dst) {
    if (!j.contains(key)) return;
    const Json& v = j.at(key);
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
      throw InputError(
          src, where + "/" + key,
          "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    dst = v.get<int>();
  };
  int_field("width", 8, 8192, o.camera.width_px);
  int_field("height", 8, 8192, o.camera.height_px);
  if (j.contains("noise")) {
    if (!j.at("noise").is_boolean())
      throw InputError(src, where + "/noise", "expected true or false");
    o.noise.enabled = j.at("noise").get<bool>();
  }
  if (o.camera.view != "top" && o.camera.view != "oblique")
    throw InputError(src, where + "/camera", "expected \"top\" or \"oblique\"");
  auto number = [&](const Json& obj, const char* key, const std::string& at, double& dst) {
    if (!obj.contains(key)) return;
    if (!obj.at(key).is_number()) throw InputError(src, at + "/" + key, "expected a number");
    dst = obj.at(key).get<double>();
  };
  if (j.contains("table")) {
    const Json& t = j.at("table");
    const std::string at = where + "/table";
    if (!t.is_object()) throw InputError(src, at, "expected an object");
    auto range = [&](const char* key, double& lo, double& hi) {
      if (!t.contains(key)) return;
      const Json& r = t.at(key);
      if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number())
        throw InputError(src, at + "/" + key, "expected [min, max] in metres");
      lo = r[0].get<double>();
      hi = r[1].get<double>();
    };
    range("x_m", o.table.x_min_m, o.table.x_max_m);
    range("y_m", o.table.y_min_m, o.table.y_max_m);
    number(t, "thickness_m", at, o.table.thickness_m);
    number(t, "floor_below_m", at, o.table.floor_below_table_m);
    if (t.contains("floor")) {
      const std::string f = require_string(t, "floor", src, at);
      if (f != "plain" && f != "carpet")
        throw InputError(src, at + "/floor", "expected \"plain\" or \"carpet\"");
      o.table.floor = floor_look_from_string(f, "floor");
    }
    if (const std::string p = table_problem(o.table); !p.empty()) throw InputError(src, at, p);
  }
  if (j.contains("layout")) {
    const std::string l = require_string(j, "layout", src, where);
    if (l != "apart" && l != "clutter")
      throw InputError(src, where + "/layout", "expected \"apart\" or \"clutter\"");
    o.layout = synth_layout_from_string(l, "layout");
  }
  number(j, "touching", where, o.clutter.touching);
  if (!(o.clutter.touching >= 0.0 && o.clutter.touching <= 1.0))
    throw InputError(src, where + "/touching", "expected a probability in [0, 1]");
  for (const bool nested : {false, true}) {
    const char* key = nested ? "nested" : "stacked";
    if (!j.contains(key)) continue;
    const Json& list = j.at(key);
    const std::string at = where + "/" + key;
    if (!list.is_array())
      throw InputError(src, at, "expected a list of [child, parent] object names");
    for (const Json& pair : list) {
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_string() || !pair[1].is_string())
        throw InputError(src, at, "expected a list of [child, parent] object names");
      (nested ? o.clutter.nested : o.clutter.stacked)
          .push_back({pair[0].get<std::string>(), pair[1].get<std::string>()});
    }
  }
  if (o.layout != SynthLayout::clutter &&
      (!o.clutter.stacked.empty() || !o.clutter.nested.empty() || o.clutter.touching != 0.0))
    throw InputError(src, where,
                     "\"stacked\", \"nested\" and \"touching\" need \"layout\": \"clutter\"");
}

}  // namespace

SynthManifest read_synth_manifest(const std::filesystem::path& path) {
  const std::string src = path.string();
  const Json j = read_json_file(path);
  if (!j.is_object()) throw InputError(src, "", "expected a JSON object");
  SynthManifest m;
  m.name = require_string(j, "name", src, "");
  if (j.contains("description")) m.description = require_string(j, "description", src, "");
  SynthOptions defaults;
  if (j.contains("defaults")) {
    if (!j.at("defaults").is_object()) throw InputError(src, "/defaults", "expected an object");
    apply_view_fields(j.at("defaults"), defaults, src, "/defaults");
  }
  const Json& scenes = require(j, "scenes", src, "");
  if (!scenes.is_array() || scenes.empty())
    throw InputError(src, "/scenes", "expected a non-empty list");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const std::string where = "/scenes/" + std::to_string(i);
    const Json& s = scenes[i];
    if (!s.is_object()) throw InputError(src, where, "expected an object");
    ManifestScene ms;
    ms.options = defaults;
    ms.id = require_string(s, "id", src, where);
    if (ms.id.empty() || ms.id.find_first_of("/\\") != std::string::npos || ms.id == "." ||
        ms.id == "..")
      throw InputError(src, where + "/id", "expected a plain folder name");
    if (!ids.insert(ms.id).second)
      throw InputError(src, where + "/id", "duplicate id '" + ms.id + "'");
    const Json& seed = require(s, "seed", src, where);
    if (!seed.is_number_unsigned())
      throw InputError(src, where + "/seed", "expected a non-negative integer");
    ms.options.seed = seed.get<std::uint64_t>();
    int modes = 0;
    if (s.contains("task")) {
      ms.options.task = require_string(s, "task", src, where);
      ++modes;
    }
    if (s.contains("objects")) {
      const Json& list = s.at("objects");
      if (!list.is_array() || list.empty())
        throw InputError(src, where + "/objects", "expected a list of categories");
      for (const Json& c : list) {
        if (!c.is_string() || !is_object_category(c.get<std::string>()))
          throw InputError(src, where + "/objects",
                           "expected category names (" + join(object_categories(), ", ") + ")");
        ms.options.objects.push_back(c.get<std::string>());
      }
      ++modes;
    }
    if (s.contains("n_objects")) {
      const Json& n = s.at("n_objects");
      const long long total = static_cast<long long>(object_categories().size());
      if (!n.is_number_integer() || n.get<long long>() < 2 || n.get<long long>() > total)
        throw InputError(src, where + "/n_objects",
                         "expected an integer in [2, " + std::to_string(total) + "]");
      ms.options.n_objects = n.get<int>();
      ++modes;
    }
    if (modes != 1)
      throw InputError(src, where, "expected exactly one of \"task\", \"objects\", \"n_objects\"");
    if (!ms.options.task.empty() && find_synth_task(ms.options.task) == nullptr)
      throw InputError(src, where + "/task",
                       "expected one of " + synth_task_names() + ", got '" + ms.options.task + "'");
    apply_view_fields(s, ms.options, src, where);
    m.scenes.push_back(ms);
  }
  return m;
}

}  // namespace tasc
