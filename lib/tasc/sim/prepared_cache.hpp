#pragma once
// The prepared-scene cache (issue 21, docs/replay.md "Prepared-scene cache"): a replay scene's
// expensive part (the graph, its node-to-grounding index and each node's grasp candidates) stored
// under a content-addressed key, so that shards, reruns and calibration loops prepare a scene
// once. Everything else of a ReplayScene (world objects, node matching, grasp evidence, the pair
// queries' state, the nodes' points for image-reading providers) is recomputed from the scene and
// the cached part on every load: it is cheap and keeps the entry small.
//
// Entry file: <folder>/<key>.json.zst, one zstd frame with a content checksum holding a JSON
// object {"format": "tasc-prepared-scene", "format_version", "key", "key_material", "scene",
// "graph" (the graph.json schema), "graph_world_from_cam" (its exact 16 numbers, when it has one),
// "grounded_index": [per node], "node_grasps": [per node: [
// {"world_from_grasp": 4x4 row-major, "width_m", "score", "object", "contact_depth_m",
// "flipped"}]]}. A read is verified: a missing entry is a silent miss; an entry that does not
// decompress, parse, validate or carry the expected key is a miss with one warning naming the
// file, and the caller recomputes (and rewrites) it.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tasc/graph/graph.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct SceneSetupOptions;

// Bump when scene preparation (grounding, graph building, grasp sampling, the fallback grasps)
// changes what it computes for the same inputs: every existing entry becomes a miss. Option
// values are in the key already, and so is the fingerprint below, which already changes with the
// code of this build; the version says it in the entry, and covers what the fingerprint cannot
// see (a library upgrade that changes results, say).
inline constexpr int kScenePreparationVersion = 1;
// SHA-256 over the sources of the modules a prepared scene depends on (core, geometry, scene,
// perception, graph, grasp, vlm and sim's preparation files), computed at build time
// (cmake/WritePreparationFingerprint.cmake).
const char* preparation_sources_sha256();

// The folder name of the default cache, beside the dataset folder.
inline constexpr const char* kPreparedCacheFolderName = ".tasc-cache";
// `<parent of dataset>/.tasc-cache` (a trailing slash of `dataset` is ignored).
std::filesystem::path default_prepared_cache_folder(const std::filesystem::path& dataset);

// The cached part of a prepared scene.
struct PreparedSceneParts {
  InteractionGraph graph;
  std::vector<std::size_t> grounded_index;  // per node: index into the grounding's objects
  std::vector<std::vector<GraspCandidate>> node_grasps;  // per node
};

// SHA-256 (hex) over every regular file below `folder` (not inside a .tasc-cache folder), in
// sorted relative-path order, of "<relative path>\0<size>\0<bytes>".
// InputError(file, ...) when a file cannot be read.
std::string scene_folder_sha256(const std::filesystem::path& folder);

// The canonical JSON text (compact) the key hashes: the preparation version, the scene folder's
// hash, the VLM provider, the prompt templates, and every grounding, graph, grasp and setup option.
std::string prepared_scene_key_material(const Scene& scene, const std::string& vlm_provider,
                                        const SceneSetupOptions& options);
std::string prepared_scene_key(const std::string& key_material);  // SHA-256 hex of it

class PreparedSceneCache {
 public:
  explicit PreparedSceneCache(std::filesystem::path folder) : folder_(std::move(folder)) {}
  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path entry_path(const std::string& key) const;
  // The entry of `key`, verified; nullopt on a miss (a warning when the file exists but is not a
  // valid entry of this key). `scene_id` only names the scene in messages.
  std::optional<PreparedSceneParts> load(const std::string& key, const std::string& scene_id) const;
  // Writes the entry atomically (temporary sibling + rename: concurrent writers of one key each
  // rename a complete file). A failure to write is a warning, never an error: the result is
  // already computed.
  void store(const std::string& key, const std::string& key_material, const std::string& scene_id,
             const PreparedSceneParts& parts) const;
  std::size_t hits() const { return hits_; }      // valid entries loaded so far
  std::size_t stores() const { return stores_; }  // entries written so far

 private:
  std::filesystem::path folder_;
  mutable std::atomic<std::size_t> hits_{0}, stores_{0};
};

// The entry's bytes and their parse (exposed for tests and for `zstd -dc` documentation).
std::string format_prepared_entry(const std::string& key, const std::string& key_material,
                                  const std::string& scene_id, const PreparedSceneParts& parts);
// InputError(source, field, ...) when the bytes are not a valid entry for `key`.
PreparedSceneParts parse_prepared_entry(const std::string& bytes, const std::string& key,
                                        const std::string& source);

}  // namespace tasc
