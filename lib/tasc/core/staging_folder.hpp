#pragma once
// A folder of outputs that appears all at once: files are written into a temporary sibling
// folder, and commit() renames it onto the final path (replacing an earlier result when
// `replace` is set). If the object dies without commit() (an error), the temporary folder is
// removed and whatever was at the final path before is untouched.
#include <filesystem>

namespace tasc {

class StagingFolder {
 public:
  // Throws OutputError when the parent cannot be created, or when `final_path` exists, is not
  // empty and `replace` is false.
  StagingFolder(std::filesystem::path final_path, bool replace);
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::filesystem::path& path() const { return temp_; }  // write here
  const std::filesystem::path& final_path() const { return final_; }
  void commit();  // OutputError on failure

 private:
  std::filesystem::path final_, temp_;
  bool replace_ = false, committed_ = false;
};

}  // namespace tasc
