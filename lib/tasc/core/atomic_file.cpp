#include "tasc/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <system_error>

#include "tasc/core/error.hpp"

namespace fs = std::filesystem;

namespace tasc {

fs::path temporary_sibling(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp." << ::getpid() << "." << counter++;
  return path.parent_path() / name.str();
}

AtomicFileWriter::AtomicFileWriter(fs::path path, bool binary) : path_(std::move(path)) {
  std::error_code ec;
  if (path_.has_parent_path()) {
    fs::create_directories(path_.parent_path(), ec);
    if (ec)
      throw OutputError(path_.parent_path().string(), "cannot create folder: " + ec.message());
  }
  temp_ = temporary_sibling(path_);
  out_.open(temp_, binary ? std::ios::out | std::ios::binary | std::ios::trunc
                          : std::ios::out | std::ios::trunc);
  if (!out_)
    throw OutputError(path_.string(), std::string("cannot write: ") + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFileWriter::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    std::error_code ec;
    fs::remove(temp_, ec);
    committed_ = true;
    throw OutputError(path_.string(), "write failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(temp_, path_, ec);
  if (ec) {
    fs::remove(temp_, ec);
    committed_ = true;
    throw OutputError(path_.string(), "cannot rename temporary file into place: " + ec.message());
  }
  committed_ = true;
}

void write_file_atomically(const fs::path& path, std::string_view contents, bool binary) {
  AtomicFileWriter w(path, binary);
  w.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  w.commit();
}

std::string read_text_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), "", "file not found");
  if (fs::is_directory(path, ec))
    throw InputError(path.string(), "", "is a folder, expected a file");
  // Regular files are checked before reading; anything else (a FIFO, /dev/zero) is read with the
  // same cap, since its size is unknown until read.
  const std::uintmax_t size = fs::is_regular_file(path, ec) ? fs::file_size(path, ec) : 0;
  if (!ec && size > kMaxTextFileBytes) {
    throw InputError(
        path.string(), "file size",
        "larger than the limit of " + std::to_string(kMaxTextFileBytes >> 20) + " MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", std::string("cannot read: ") + std::strerror(errno));
  std::string text;
  if (!ec) text.reserve(static_cast<std::size_t>(size));
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxTextFileBytes) {
      throw InputError(
          path.string(), "file size",
          "larger than the limit of " + std::to_string(kMaxTextFileBytes >> 20) + " MiB");
    }
  }
  if (in.bad()) throw InputError(path.string(), "", "read error");
  return text;
}

}  // namespace tasc
