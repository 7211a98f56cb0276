#include "tasc/sim/dataset_scenes.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <optional>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/sim/prepared_cache.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {

Scene load_replay_scene(const std::filesystem::path& folder, bool prepared_cache) {
  return prepared_cache ? load_scene_description(folder) : load_scene(folder);
}

std::vector<std::unique_ptr<ReplayScene>> prepare_replay_scenes(
    const std::vector<const Scene*>& scenes, const SceneSetupChoice& choice) {
  VlmOptions vo;
  vo.provider = choice.vlm;
  vo.openai = openai_options_from_environment();
  const std::shared_ptr<VlmProvider> vlm = make_vlm_provider(vo);
  SceneSetupOptions so;
  so.graph.grounding.segmentation = choice.segmentation;
  so.graph.grounding.seed = choice.seed;
  so.graph.query_constraints = true;
  so.seed = choice.seed;
  std::optional<PreparedSceneCache> cache;
  if (!choice.prepared_cache.empty()) cache.emplace(choice.prepared_cache);
  std::vector<std::unique_ptr<ReplayScene>> out(scenes.size());
  std::atomic<std::size_t> done{0};
  parallel_for(scenes.size(), choice.threads, [&](std::size_t i) {
    out[i] = prepare_replay_scene(*scenes[i], vlm, so, cache ? &*cache : nullptr);
    spdlog::debug("[{}/{}] prepared {}", ++done, scenes.size(), scenes[i]->id);
  });
  if (cache)
    spdlog::info("prepared-scene cache {}: {} of {} scenes read from it, {} stored",
                 cache->folder().string(), cache->hits(), scenes.size(), cache->stores());
  return out;
}

std::vector<const ReplayScene*> DatasetScenes::views() const {
  std::vector<const ReplayScene*> v;
  for (const auto& s : prepared) v.push_back(s.get());
  return v;
}

DatasetScenes prepare_dataset_scenes(const std::filesystem::path& dataset,
                                     const std::vector<std::string>& tasks,
                                     const SceneSetupChoice& choice) {
  DatasetScenes out;
  for (const auto& f : list_dataset_scenes(dataset))
    out.loaded.push_back(load_replay_scene(f, !choice.prepared_cache.empty()));
  std::set<std::string> present;
  for (const Scene& s : out.loaded)
    if (s.truth && !s.truth->task.empty()) present.insert(s.truth->task);
  for (const std::string& t : tasks)
    if (!present.count(t))
      throw UsageError("--tasks", "no scene of the dataset has task '" + t + "'");
  std::vector<const Scene*> needed;
  for (const Scene& s : out.loaded)
    if (s.truth && !s.truth->task.empty() &&
        (tasks.empty() || std::find(tasks.begin(), tasks.end(), s.truth->task) != tasks.end()))
      needed.push_back(&s);
  if (needed.empty())
    throw InputError(dataset.string(), "ground_truth.task", "no scene has a task to replay");
  std::sort(needed.begin(), needed.end(),
            [](const Scene* a, const Scene* b) { return a->id < b->id; });
  for (std::size_t i = 1; i < needed.size(); ++i)
    if (needed[i]->id == needed[i - 1]->id)
      throw InputError(dataset.string(), "scene ids",
                       "two scene folders have the id '" + needed[i]->id + "'");
  spdlog::info("preparing {} scenes (oracle graph, {} grounding, grasp candidates)", needed.size(),
               to_string(choice.segmentation));
  out.prepared = prepare_replay_scenes(needed, choice);
  return out;
}

}  // namespace tasc
