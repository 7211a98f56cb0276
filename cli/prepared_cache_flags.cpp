#include "cli/prepared_cache_flags.hpp"

#include "tasc/sim/prepared_cache.hpp"

namespace tasc::cli {

void add_prepared_cache_flags(CLI::App& sub, PreparedCacheFlags& flags) {
  auto* dir = sub.add_option(
      "--prepared-cache", flags.folder,
      "folder of the prepared-scene cache (graphs and grasp candidates; default: .tasc-cache/ "
      "beside the dataset)");
  sub.add_flag("--no-prepared-cache", flags.off, "prepare every scene afresh and store nothing")
      ->excludes(dir);
}

std::filesystem::path prepared_cache_folder(const PreparedCacheFlags& flags,
                                            const std::filesystem::path& dataset) {
  if (flags.off) return {};
  if (!flags.folder.empty()) return flags.folder;
  return default_prepared_cache_folder(dataset);
}

}  // namespace tasc::cli
