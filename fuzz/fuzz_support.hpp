#pragma once
// Shared pieces of the libFuzzer targets (fuzz/README.md). A parser may reject any input, but only
// by throwing tasc::Error (InputError / UsageError): every other exception escapes the target and
// libFuzzer reports it as a crash, as it does for sanitizer findings, hangs and leaks.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tasc/core/error.hpp"

namespace tasc::fuzz {

// A private scratch folder for readers that only take a path (created once per process; each
// input overwrites the same file, so a run leaves one small folder behind under $TMPDIR).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("tasc-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data,
                                         std::size_t size) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();  // the scratch folder itself is broken: not a parser finding
  return p;
}

inline std::string as_text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs f; a tasc::Error is the expected rejection of a bad input.
template <class F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const tasc::Error&) {
  }
}

}  // namespace tasc::fuzz
