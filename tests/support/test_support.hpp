#pragma once
// Shared test helpers: a temporary folder per test and running the `tasc` binary.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

// Whether this build runs under AddressSanitizer, whose allocator replaces glibc's (its mallopt
// returns 0). GCC defines __SANITIZE_ADDRESS__, clang only answers __has_feature.
#if defined(__SANITIZE_ADDRESS__)
#define TASC_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TASC_TEST_ASAN 1
#endif
#endif

namespace tasc::test {

#if defined(TASC_TEST_ASAN)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif

// The malloc variables glibc 2.36 reads at start-up besides GLIBC_TUNABLES (malloc/arena.c,
// ptmalloc_init), listed here on their own so that a name missing from the library's list fails.
inline constexpr const char* kGlibcMallocVariables[] = {
    "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "MALLOC_MMAP_MAX_"};

// Whether the user set malloc: a glibc.malloc tunable or one of the variables.
inline bool user_set_malloc() {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "glibc.malloc.")) return true;
  for (const char* variable : kGlibcMallocVariables)
    if (std::getenv(variable)) return true;
  return false;
}

// The message of the std::invalid_argument that call() throws, or "(nothing thrown)".
template <class Call>
std::string invalid_argument_message(const Call& call) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

// Whether text holds part.
inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "tasc-test-XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data())) std::abort();
    path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Path of the built binary (set by ctest in $TASC_BIN).
inline std::string tasc_binary() {
  const char* bin = std::getenv("TASC_BIN");
  return bin ? bin : "tasc";
}

// The prepared-scene cache of the test process: a temporary folder, so that a test never leaves
// the default .tasc-cache/ beside tests/data (docs/replay.md "Prepared-scene cache").
inline const std::filesystem::path& test_prepared_cache() {
  static const TempDir cache;
  return cache.path();
}

// `args` with --prepared-cache <test_prepared_cache()> added when they prepare scenes of a dataset
// or scene folder (replay, calibrate-user) and name no cache flag themselves.
inline std::vector<std::string> with_test_prepared_cache(std::vector<std::string> args) {
  const auto has = [&args](const char* flag) {
    for (const auto& a : args)
      if (a == flag) return true;
    return false;
  };
  const bool prepares =
      (has("replay") || has("calibrate-user")) && (has("--dataset") || has("--scene"));
  if (prepares && !has("--prepared-cache") && !has("--no-prepared-cache"))
    args.insert(args.end(), {"--prepared-cache", test_prepared_cache().string()});
  return args;
}

// Runs `tasc <args>` (args are shell-quoted here) and captures stdout, stderr and the exit code.
// Scene preparation goes through the test process's temporary cache (with_test_prepared_cache).
inline RunResult run_tasc(const std::vector<std::string>& raw_args) {
  TempDir tmp;
  const std::vector<std::string> args = with_test_prepared_cache(raw_args);
  std::string cmd = "'" + tasc_binary() + "'";
  for (const auto& a : args) {
    std::string q;
    for (char c : a) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    cmd += " '" + q + "'";
  }
  const auto out = tmp / "stdout", err = tmp / "stderr";
  cmd += " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// Number of non-empty lines in a text.
inline int count_lines(const std::string& text) {
  int n = 0;
  std::istringstream ss(text);
  for (std::string line; std::getline(ss, line);)
    if (!line.empty()) ++n;
  return n;
}

}  // namespace tasc::test
