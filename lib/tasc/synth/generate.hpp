#pragma once
// Synthetic scene generation: pick objects, place them on the table, render RGB-D, add sensor
// noise, and fill the ground truth (objects, relations, the required relation). World = FR3 base
// frame (x forward, z up), table top at z = PlacementOptions::table_height_m (0 by default).
#include <cstdint>
#include <string>
#include <vector>

#include "tasc/scene/scene.hpp"
#include "tasc/synth/clutter.hpp"
#include "tasc/synth/depth_noise.hpp"
#include "tasc/synth/object_library.hpp"
#include "tasc/synth/placement.hpp"
#include "tasc/synth/render.hpp"
#include "tasc/synth/synth_camera.hpp"

namespace tasc {

// A relation the library knows between two categories (TASC convention for the constraints:
// actor axis, target axis, sign). Scenes get one relation per present actor/target pair.
struct RelationRule {
  std::string actor, action, target;
  std::vector<AxisConstraint> constraints;
};
const std::vector<RelationRule>& relation_rules();
// How many of the first relation_rules() a seeded `--n-objects` scene draws its required pair
// from, and the rules of scenes without a task: those that existed before the real-robot tasks
// (orange -> scale, tube -> mug, drawer -> cabinet hold in task scenes only), so the older
// datasets stay the same.
inline constexpr std::size_t kDrawnRelationRules = 10;

// The paper's tasks. Simulation (banana-plate, marker-mug, hammer-peg): the six objects plate,
// peg_block, banana, hammer, mug, marker, one relation required. Real robot (scale-fruits,
// insert-tube, open-drawer): the task's objects among a few distractors; scale-fruits requires
// two relations in sequence (banana, then orange onto the scale).
struct SynthTask {
  std::string name;
  std::vector<std::string> objects;  // categories
  std::vector<std::pair<std::string, std::string>>
      required;  // (actor, target) categories, in order
};
const std::vector<SynthTask>& synth_tasks();
// The task of that name, or nullptr.
const SynthTask* find_synth_task(const std::string& name);
// "banana-plate, marker-mug, ..." for messages.
std::string synth_task_names();

// How objects are laid out: apart (footprint rectangles >= 2 cm apart, placement.hpp) or
// clutter (touching, stacked and nested objects, clutter.hpp).
enum class SynthLayout { apart, clutter };
std::string to_string(SynthLayout layout);
// Throws UsageError(field, ...) for anything but "apart" / "clutter".
SynthLayout synth_layout_from_string(const std::string& text, const std::string& field);

struct SynthOptions {
  std::uint64_t seed = 0;
  // Exactly one of: a task name, a list of categories (repeats allowed: "can_1", "can_2"), or a
  // number of distinct categories picked by the seed (>= 2, including at least one related pair).
  std::string task;
  std::vector<std::string> objects;
  int n_objects = 0;
  SynthCameraOptions camera;
  DepthNoiseOptions noise;  // noise.enabled = false for --no-noise
  PlacementOptions placement;
  SynthLayout layout = SynthLayout::apart;
  ClutterOptions clutter;  // layout clutter only (stacked/nested/touching refused otherwise)
  TableOptions table;      // table extent, slab thickness, floor (defaults: the original table)
  unsigned threads = 0;    // render threads (0 = all cores); output does not depend on it
};

// The canonical arguments that reproduce `options` ("--seed 3 --task banana-plate --camera top
// --width 640 --height 480" [+ " --no-noise"] [+ table and clutter flags when they differ from
// the defaults]), recorded in Scene::generator.
std::string synth_arguments(const SynthOptions& options);

struct GeneratedScene {
  Scene scene;
  std::vector<SceneObject> objects;  // meshes and poses, in ground-truth order (label_id = i + 1)
};

// Throws UsageError for an unknown task/category, a bad object count or camera; InputError
// ("placement", ...) when the objects do not fit on the table.
GeneratedScene generate_synthetic_scene(const SynthOptions& options, const std::string& scene_id);

// A dataset manifest (datasets/<name>.json): {"name", "description", "defaults": {camera, width,
// height, noise, table, layout, touching}, "scenes": [{"id", "seed", one of "task" / "objects" /
// "n_objects", optional overrides of the defaults, "stacked" / "nested": [[child, parent], ...]}]}
// (docs/synth.md). Throws InputError(path, JSON pointer, expected) on any problem.
struct ManifestScene {
  std::string id;
  SynthOptions options;
};
struct SynthManifest {
  std::string name, description;
  std::vector<ManifestScene> scenes;
};
SynthManifest read_synth_manifest(const std::filesystem::path& path);

}  // namespace tasc
