#pragma once
// The VLM stage behind one interface. Providers:
//   recorded  replies stored in the scene's vlm/ folder (tagged TASC text or JSON)
//   openai    a live OpenAI-compatible chat-completions server (vLLM, Ollama, hosted APIs); every
//             reply that parses is cached into the scene's vlm/ folder, so a rerun with
//             `recorded` reproduces it offline
//   oracle    replies generated from the scene's ground truth, with optional seeded error
//             injection; always labelled "oracle" in outputs
//   none      no VLM: perception only (the graph builder names clusters object_<k>, no edges)
// Recorded layout (docs/formats.md): vlm/scene.txt | vlm/scene.json, and
// vlm/constraints/<actor_id>__<target_id>.txt | .json, ids from tasc::identifier_from_name, and
// vlm/pairs/<actor_id>__<target_id>.txt | .json for the pair queries of TASC-minus (below).
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/scene/scene.hpp"
#include "tasc/vlm/reply_parser.hpp"

namespace tasc {

struct VlmImage {
  std::string name;       // e.g. "rgb.png", "hammer__peg_block_top.png"
  std::string png_bytes;  // PNG-encoded image
};

struct SceneQuery {
  std::string scene_id;
  std::filesystem::path scene_folder;   // where recorded replies live and live replies are cached
  std::vector<VlmImage> images;         // the RGB view
  std::string prompt;                   // filled scene prompt
  const SceneTruth* truth = nullptr;    // for the oracle
  const CameraModel* camera = nullptr;  // for the oracle's 2-D hints (needs world_from_cam)
};

struct ConstraintQuery {
  std::string scene_id;
  std::filesystem::path scene_folder;
  std::string actor_name, action, target_name;  // as the scene reply named them
  std::vector<VlmImage> images;                 // axis overlays of the pair
  std::string prompt;                           // filled constraint prompt
  const SceneTruth* truth = nullptr;
  // The perceived canonical axes (columns, world frame) that the overlays show and that the
  // answer's indices refer to. The oracle maps the ground-truth constraints onto them, as a
  // model looking at the overlays would; identity when unknown.
  Eigen::Matrix3d actor_axes_world = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d target_axes_world = Eigen::Matrix3d::Identity();
};

// The reply to a pair query: a (held, target) pair asked about with the constraints prompt and no
// relation from the graph (TASC-minus asks it at run time for the pair it predicts). `action` is
// what the provider thinks the pair is for, when it says (the oracle does; a model answering the
// constraints prompt does not, so it is "" for recorded and openai replies).
struct PairReply {
  std::string action;
  std::vector<AxisConstraint> constraints;
};

// The action a pair query's prompt names: the pair has no relation, so the prompt asks how the
// held object must be oriented to be used with the target at all.
inline constexpr const char* kPairQueryAction = "use";

// What an oracle may get wrong on purpose (robustness studies). Probabilities per item, seeded.
struct OracleErrors {
  double drop_relation = 0.0;      // each true relation is left out
  double spurious_relation = 0.0;  // per scene: one relation between unrelated objects is added
  double flip_sign = 0.0;          // each constraint's sign is flipped
  double swap_axis = 0.0;          // each constraint's actor axis is replaced by another index
  std::uint64_t seed = 0;
  bool any() const {
    return drop_relation > 0 || spurious_relation > 0 || flip_sign > 0 || swap_axis > 0;
  }
};

// What the oracle did, for checking that metrics drop by what was injected.
struct OracleLog {
  std::vector<std::string> dropped;  // "actor-action-target"
  std::vector<std::string> spurious;
  std::vector<std::string> corrupted;  // "actor-action-target" whose constraints were altered
};

// A chat completion of max_tokens text is a few kB; 16 MiB leaves room for any server's framing.
inline constexpr std::size_t kMaxOpenAiReplyBytes = std::size_t{16} << 20;

struct OpenAiOptions {
  std::string base_url = "http://127.0.0.1:8000/v1";  // config / $TASC_VLM_BASE_URL
  std::string model = "Qwen/Qwen2.5-VL-7B-Instruct";  // config / $TASC_VLM_MODEL
  std::string api_key;      // $TASC_VLM_API_KEY or $OPENAI_API_KEY; empty: no Authorization header
  double timeout_s = 60.0;  // per request (connect + read)
  int retries = 2;          // further attempts after a timeout, connection error or HTTP 5xx/429
  double retry_backoff_s = 1.0;  // doubled after each attempt
  int max_tokens = 1024;
  double temperature = 0.0;   // deterministic decoding where the server honours it
  bool cache_replies = true;  // write parsed replies into <scene>/vlm/
  // Largest server reply read (docs/formats.md, Limits); a longer one is cut off while it streams
  // in and reported as bad input, so a misbehaving server cannot exhaust memory.
  std::size_t max_reply_bytes = kMaxOpenAiReplyBytes;
};

// The VLM providers (the list at the top of this file); graph.json's provenance `vlm`, the --vlm
// flag, the prepared-scene cache key.
enum class VlmKind { kRecorded, kOpenai, kOracle, kNone };
inline constexpr NameTable<VlmKind, 4> kVlmKindNames = {{{VlmKind::kRecorded, "recorded"},
                                                         {VlmKind::kOpenai, "openai"},
                                                         {VlmKind::kOracle, "oracle"},
                                                         {VlmKind::kNone, "none"}}};
inline const char* to_string(VlmKind k) { return detail::name_in(kVlmKindNames, k); }
inline std::optional<VlmKind> vlm_kind_from_string(std::string_view name) {
  return detail::value_in(kVlmKindNames, name);
}

struct VlmOptions {
  VlmKind provider = VlmKind::kRecorded;
  OpenAiOptions openai;
  OracleErrors oracle_errors;
};

class VlmProvider {
 public:
  virtual ~VlmProvider() = default;
  virtual VlmKind kind() const = 0;
  std::string name() const { return to_string(kind()); }
  // Objects and candidate interactions. Throws InputError for a malformed or missing reply,
  // tasc::Error (exit 1) when a server cannot be reached.
  virtual VlmSceneReply query_scene(const SceneQuery& query) = 0;
  // Axis constraints of one candidate interaction.
  virtual std::vector<AxisConstraint> query_constraints(const ConstraintQuery& query) = 0;
  // A pair query (query.action = kPairQueryAction, the prompt filled with it). Every provider
  // answers: recorded from vlm/pairs/ (a missing reply is an InputError naming the pair and the
  // file), openai live (cached into vlm/pairs/), oracle by its pair policy (docs/replay.md,
  // "TASC-minus"), none with no constraints.
  virtual PairReply query_pair(const ConstraintQuery& query) = 0;
  virtual const OracleLog* oracle_log() const { return nullptr; }
};

// The oracle's answer to a pair query for a pair with no true relation (docs/replay.md,
// "TASC-minus"): from the target's category, or from its shape for a category not in the table
// (a wall means an opening). Constraints in the objects' canonical axes.
struct OraclePairPolicy {
  std::string category;
  std::string action;
  std::vector<AxisConstraint> constraints;
  std::string reason;
};
const std::vector<OraclePairPolicy>& oracle_pair_policies();
const OraclePairPolicy& oracle_pair_policy(const std::string& category,
                                           const std::map<std::string, double>& shape_params);

std::unique_ptr<VlmProvider> make_vlm_provider(const VlmOptions& options);
// Reads base URL, model and key from the environment where set ($TASC_VLM_BASE_URL, ...).
OpenAiOptions openai_options_from_environment(OpenAiOptions defaults = {});

// File names of recorded replies (relative to the scene folder).
std::filesystem::path recorded_scene_reply_stem();  // "vlm/scene"
std::filesystem::path recorded_constraint_reply_stem(const std::string& actor_name,
                                                     const std::string& target_name);
std::filesystem::path recorded_pair_reply_stem(const std::string& actor_name,
                                               const std::string& target_name);

// Built-in prompt templates (configs/prompts/, embedded at build time): "scene", "constraints".
// A folder given by the user overrides them (file <name>.txt). Throws InputError when a given
// folder lacks the file.
std::string prompt_template(const std::string& name,
                            const std::filesystem::path& override_folder = {});

}  // namespace tasc
