#include "tasc/vlm/provider.hpp"

#include <cstdlib>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/text.hpp"
#include "tasc/vlm/providers_internal.hpp"

namespace tasc {

std::filesystem::path recorded_scene_reply_stem() { return std::filesystem::path("vlm") / "scene"; }

std::filesystem::path recorded_constraint_reply_stem(const std::string& actor,
                                                     const std::string& target) {
  return std::filesystem::path("vlm") / "constraints" /
         (identifier_from_name(actor) + "__" + identifier_from_name(target));
}

std::filesystem::path recorded_pair_reply_stem(const std::string& actor,
                                               const std::string& target) {
  return std::filesystem::path("vlm") / "pairs" /
         (identifier_from_name(actor) + "__" + identifier_from_name(target));
}

std::unique_ptr<VlmProvider> make_vlm_provider(const VlmOptions& options) {
  switch (options.provider) {
    case VlmKind::kRecorded:
      return make_recorded_provider();
    case VlmKind::kOracle:
      return make_oracle_provider(options.oracle_errors);
    case VlmKind::kOpenai:
      return make_openai_provider(options.openai);
    case VlmKind::kNone:
      return make_none_provider();
  }
  return make_none_provider();  // not reached: every kind is handled above
}

OpenAiOptions openai_options_from_environment(OpenAiOptions o) {
  if (const char* v = std::getenv("TASC_VLM_BASE_URL"); v && *v) o.base_url = v;
  if (const char* v = std::getenv("TASC_VLM_MODEL"); v && *v) o.model = v;
  if (const char* v = std::getenv("TASC_VLM_API_KEY"); v && *v) {
    o.api_key = v;
  } else if (const char* k = std::getenv("OPENAI_API_KEY"); k && *k) {
    o.api_key = k;
  }
  return o;
}

std::string prompt_template(const std::string& name, const std::filesystem::path& folder) {
  if (!folder.empty()) return read_text_file(folder / (name + ".txt"));
  const std::string* builtin = builtin_prompt(name);
  if (!builtin) throw Error("internal: no built-in prompt '" + name + "'");
  return *builtin;
}

// ---------------------------------------------------------------------------------------------
// recorded

namespace {

// The reply file for a stem: .txt (tagged) or .json; InputError(<stem>.txt, field, ...) when
// neither exists.
std::filesystem::path find_reply(const std::filesystem::path& folder,
                                 const std::filesystem::path& stem, const std::string& field = "",
                                 const std::string& what = "VLM reply") {
  for (const char* ext : {".txt", ".json"}) {
    auto p = folder / stem;
    p += ext;
    if (std::filesystem::exists(p)) return p;
  }
  auto txt = folder / stem;
  txt += ".txt";
  throw InputError(
      txt.string(), field,
      "no recorded " + what + " (nor .json); record one with --vlm openai or use --vlm oracle");
}

class RecordedProvider final : public VlmProvider {
 public:
  VlmKind kind() const override { return VlmKind::kRecorded; }
  VlmSceneReply query_scene(const SceneQuery& q) override {
    const auto path = find_reply(q.scene_folder, recorded_scene_reply_stem());
    return parse_scene_reply(read_text_file(path), path.string());
  }
  std::vector<AxisConstraint> query_constraints(const ConstraintQuery& q) override {
    const auto path =
        find_reply(q.scene_folder, recorded_constraint_reply_stem(q.actor_name, q.target_name));
    return parse_constraint_reply(read_text_file(path), path.string());
  }
  PairReply query_pair(const ConstraintQuery& q) override {
    const auto path =
        find_reply(q.scene_folder, recorded_pair_reply_stem(q.actor_name, q.target_name),
                   "pair " + q.actor_name + " -> " + q.target_name, "reply to the pair query");
    return {"", parse_constraint_reply(read_text_file(path), path.string())};
  }
};

class NoneProvider final : public VlmProvider {
 public:
  VlmKind kind() const override { return VlmKind::kNone; }
  VlmSceneReply query_scene(const SceneQuery&) override { return {}; }
  std::vector<AxisConstraint> query_constraints(const ConstraintQuery&) override { return {}; }
  PairReply query_pair(const ConstraintQuery&) override { return {}; }
};

}  // namespace

std::unique_ptr<VlmProvider> make_recorded_provider() {
  return std::make_unique<RecordedProvider>();
}
std::unique_ptr<VlmProvider> make_none_provider() { return std::make_unique<NoneProvider>(); }

}  // namespace tasc
