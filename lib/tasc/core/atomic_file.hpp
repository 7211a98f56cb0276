#pragma once
// Outputs are written to a temporary file beside the target and renamed into place on commit(),
// so a crash or an error never leaves a half-written file under the final name.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace tasc {

class AtomicFileWriter {
 public:
  // Creates the parent folder if needed. Throws OutputError when it cannot be created or written.
  explicit AtomicFileWriter(std::filesystem::path path, bool binary = false);
  ~AtomicFileWriter();  // removes the temporary file unless commit() succeeded
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ostream& stream() { return out_; }
  // Flushes, checks the stream, and renames the temporary onto the target. Throws OutputError.
  void commit();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_, temp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Convenience: the whole contents at once.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents,
                           bool binary = false);

// Largest file read_text_file accepts (docs/formats.md, "Limits"): checked from the file size
// before reading, so a huge or endless input (a device, a log gone wild) is refused, not loaded.
inline constexpr std::uintmax_t kMaxTextFileBytes = std::uintmax_t{256} << 20;

// Reads a whole file; throws InputError(path, "", "cannot read ...") when it cannot, and
// InputError(path, "file size", ...) when it is larger than kMaxTextFileBytes.
std::string read_text_file(const std::filesystem::path& path);

// A path for a temporary sibling of `path` (same folder, unique per process and call).
std::filesystem::path temporary_sibling(const std::filesystem::path& path);

}  // namespace tasc
