#pragma once
// A prepared replay scene from an in-process synthetic scene (masks grounding, oracle graph).
#include <memory>
#include <string>

#include "tasc/sim/replay.hpp"
#include "tasc/synth/generate.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc::test {

inline std::unique_ptr<ReplayScene> make_replay_scene(const std::string& task, std::uint64_t seed,
                                                      const std::string& id = "") {
  SynthOptions so;
  so.seed = seed;
  so.task = task;
  so.camera.width_px = 320;
  so.camera.height_px = 240;
  so.threads = 1;
  const GeneratedScene g =
      generate_synthetic_scene(so, id.empty() ? task + "-" + std::to_string(seed) : id);
  VlmOptions vo;
  vo.provider = VlmKind::kOracle;
  const std::shared_ptr<VlmProvider> vlm = make_vlm_provider(vo);
  SceneSetupOptions setup;
  setup.graph.grounding.segmentation = tasc::Segmentation::kMasks;
  return prepare_replay_scene(g.scene, vlm, setup);
}

}  // namespace tasc::test
