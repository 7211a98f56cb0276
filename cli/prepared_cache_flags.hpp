#pragma once
// --prepared-cache DIR / --no-prepared-cache, shared by the subcommands that prepare replay scenes
// (replay, calibrate-user): docs/replay.md "Prepared-scene cache".
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

namespace tasc::cli {

struct PreparedCacheFlags {
  std::string folder;  // "" = the default beside the dataset
  bool off = false;
};
void add_prepared_cache_flags(CLI::App& sub, PreparedCacheFlags& flags);
// The cache folder to use for scenes of `dataset` (a dataset folder, or a scene folder for an
// open-loop replay); empty when --no-prepared-cache.
std::filesystem::path prepared_cache_folder(const PreparedCacheFlags& flags,
                                            const std::filesystem::path& dataset);

}  // namespace tasc::cli
