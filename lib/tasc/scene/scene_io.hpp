#pragma once
// Scene folder I/O (format in docs/formats.md and the header comment of scene.hpp). The readers
// for two common camera conventions, so that a real capture loads without conversion, are in
// camera_io.hpp; the checks both share are internal (scene_checks.hpp).
//
// Every reader validates everything it reads and throws InputError(file, field, expected) on the
// first problem: missing/unreadable/truncated PNG, wrong bit depth or channel count, size
// mismatches between images and the camera, bad intrinsics, non-rigid poses, unknown names or
// ids, NaN/Inf anywhere, image sizes beyond the limits below (checked from the PNG header BEFORE
// decoding, so a hostile header cannot make us allocate gigabytes).
#include <filesystem>
#include <string>

#include "tasc/scene/camera_io.hpp"  // the camera readers and load_capture
#include "tasc/scene/scene.hpp"

namespace tasc {

// Documented limits (docs/formats.md, "Limits").
inline constexpr int kMaxImageSidePx = 8192;  // width and height each <= this
inline constexpr std::size_t kMaxSceneJsonBytes = 64u
                                                  << 20;  // scene.json larger than this is refused

// Scene folders of a dataset: every sub-folder (recursively) holding a scene.json, sorted.
// InputError(root, ...) when the folder is missing, cannot be listed or holds no scene.
std::vector<std::filesystem::path> list_dataset_scenes(const std::filesystem::path& root);

// Loads and validates a scene folder. `Scene::folder` = folder, `Scene::id` = scene.json "id" or
// the folder name. Masks come from masks/<object>.png or from labels.png + the "labels" table
// (never both); they are returned sorted by object name. Throws InputError naming the file
// (full path) and the field (JSON pointer such as "/camera/K", or "image" / "bit depth" for PNGs).
Scene load_scene(const std::filesystem::path& folder);
// Only scene.json (camera, ground truth, provenance), validated as by load_scene; no images and
// no masks. For a consumer that finds the rest in a cache (replay's prepared scenes) and loads the
// whole scene only on a miss.
Scene load_scene_description(const std::filesystem::path& folder);
// False for a scene from load_scene_description (a loaded or generated scene always has images).
bool scene_has_images(const Scene& scene);

struct WriteSceneOptions {
  bool overwrite = false;     // replace an existing non-empty folder (else OutputError)
  bool write_labels = false;  // masks as one 16-bit labels.png (ids from ObjectTruth::label_id
                              // when set, else 1..n) instead of masks/<object>.png
};

// Writes the whole folder (scene.json, rgb.png, depth.png, masks) so that load_scene(folder)
// returns a Scene equal to `scene` (except Scene::folder, which becomes `folder`). The folder is
// built in a temporary sibling and renamed into place at the end: on any failure nothing is left
// under `folder`. Throws InputError when `scene` itself is inconsistent (the same checks as
// load_scene; source "<scene>"), OutputError when the folder exists and is non-empty without
// options.overwrite, or when writing fails.
void write_scene(const Scene& scene, const std::filesystem::path& folder,
                 const WriteSceneOptions& options = {});

// Exact equality of everything load/write round-trips (images, camera, truth, masks, generator,
// id); `folder` is ignored. Poses compare matrix entries exactly.
bool scenes_equal(const Scene& a, const Scene& b);

}  // namespace tasc
