#pragma once
// Scenes of a dataset prepared for replay once (oracle graph, grounding, grasp candidates: the
// expensive part), for every caller that then runs many trials on them in-process: `tasc replay`
// and `tasc calibrate-user` (whose objective re-runs only the trials).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tasc/scene/scene.hpp"
#include "tasc/sim/replay.hpp"

namespace tasc {

struct SceneSetupChoice {
  Segmentation segmentation = Segmentation::kMasks;  // grounding of the methods' graph
  std::uint64_t seed = 0;                            // grounding and grasp sampling
  unsigned threads = 0;
  VlmKind vlm = VlmKind::kOracle;        // provider of the graphs and of TASC-minus's pair queries
  std::filesystem::path prepared_cache;  // the prepared-scene cache's folder; empty: no cache
};
// A scene folder as replay loads it: with a prepared-scene cache only its scene.json (the images
// are decoded later, and only for a scene the cache does not hold: prepare_replay_scene loads them
// on a miss), else the whole scene.
Scene load_replay_scene(const std::filesystem::path& folder, bool prepared_cache);
// Prepared in parallel, in the given order, through the prepared-scene cache when the choice names
// one (prepared_cache.hpp; how many came from it is logged). Every scene keeps the one provider:
// TASC-minus asks it about the pairs it predicts while the trials run.
std::vector<std::unique_ptr<ReplayScene>> prepare_replay_scenes(
    const std::vector<const Scene*>& scenes, const SceneSetupChoice& choice);

struct DatasetScenes {
  std::vector<Scene> loaded;
  std::vector<std::unique_ptr<ReplayScene>> prepared;  // those of the requested tasks, sorted by id
  std::vector<const ReplayScene*> views() const;
};
// Every scene folder of `dataset` with a task in `tasks` (all tasks when empty). UsageError
// ("--tasks") for a task no scene has; InputError when no scene has a task or two share an id.
DatasetScenes prepare_dataset_scenes(const std::filesystem::path& dataset,
                                     const std::vector<std::string>& tasks,
                                     const SceneSetupChoice& choice);

}  // namespace tasc
