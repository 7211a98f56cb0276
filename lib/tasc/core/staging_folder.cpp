#include "tasc/core/staging_folder.hpp"

#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"

namespace fs = std::filesystem;

namespace tasc {

StagingFolder::StagingFolder(fs::path final_path, bool replace)
    : final_(std::move(final_path)), replace_(replace) {
  std::error_code ec;
  if (final_.has_parent_path()) {
    fs::create_directories(final_.parent_path(), ec);
    if (ec)
      throw OutputError(final_.parent_path().string(), "cannot create folder: " + ec.message());
  }
  if (fs::exists(final_, ec) && !(fs::is_directory(final_, ec) && fs::is_empty(final_, ec)) &&
      !replace_) {
    throw OutputError(final_.string(), "exists and is not empty (use --overwrite to replace it)");
  }
  temp_ = temporary_sibling(final_);
  fs::create_directories(temp_, ec);
  if (ec) throw OutputError(temp_.string(), "cannot create folder: " + ec.message());
}

StagingFolder::~StagingFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_, ec);
  }
}

void StagingFolder::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_, ec)) {
    old = temporary_sibling(final_);
    fs::rename(final_, old, ec);
    if (ec)
      throw OutputError(final_.string(), "cannot move the earlier result aside: " + ec.message());
  }
  fs::rename(temp_, final_, ec);
  if (ec) {
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, final_, ignored);
    throw OutputError(final_.string(),
                      "cannot rename the finished folder into place: " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace tasc
