#pragma once
// Factories of the concrete providers (one .cpp each) and the embedded prompts. Internal to vlm.
#include <memory>
#include <string>

#include "tasc/vlm/provider.hpp"

namespace tasc {

std::unique_ptr<VlmProvider> make_recorded_provider();
std::unique_ptr<VlmProvider> make_none_provider();
std::unique_ptr<VlmProvider> make_oracle_provider(const OracleErrors& errors);
std::unique_ptr<VlmProvider> make_openai_provider(const OpenAiOptions& options);
const std::string* builtin_prompt(const std::string& name);  // nullptr when unknown

// Writes a reply that parsed into the scene's vlm/ folder (atomically).
void cache_reply(const std::filesystem::path& scene_folder, const std::filesystem::path& stem,
                 const std::string& text);

}  // namespace tasc
