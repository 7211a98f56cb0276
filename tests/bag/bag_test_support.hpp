#pragma once
// Bags written by an independent implementation: the spec (JSON, messages as plain values) is
// built here, tests/bag/write_bag.mjs turns it into an MCAP file through Foxglove's writers.
// The node packages come from `npm ci` in tests/ (scripts/test.sh); without them the tests skip,
// unless TASC_REQUIRE_NODE_BAGS=1 (set by scripts/test.sh), where they fail.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace tasc::test {

using Spec = nlohmann::ordered_json;

inline std::filesystem::path tests_dir() {
  return std::filesystem::path(TASC_SOURCE_DIR) / "tests";
}

// Empty when node and the pinned packages are there; else why not.
inline std::string node_writer_missing() {
  if (std::system("node --version >/dev/null 2>&1") != 0) return "node is not installed";
  if (!std::filesystem::exists(tests_dir() / "node_modules" / "@mcap" / "core"))
    return "npm packages missing: run 'npm ci' in tests/ (scripts/test.sh does)";
  return "";
}

#define REQUIRE_NODE_WRITER()                                    \
  do {                                                           \
    const std::string why = ::tasc::test::node_writer_missing(); \
    if (!why.empty()) {                                          \
      const char* req = std::getenv("TASC_REQUIRE_NODE_BAGS");   \
      if (req && std::string(req) == "1") FAIL() << why;         \
      GTEST_SKIP() << why;                                       \
    }                                                            \
  } while (0)

// Runs the node writer; returns its exit code (stderr shown on failure by the caller's ASSERT).
inline int write_bag_with_node(const Spec& spec, const std::filesystem::path& mcap) {
  const std::filesystem::path spec_path = mcap.string() + ".spec.json";
  spit(spec_path, spec.dump());
  const std::string cmd = "node '" + (tests_dir() / "bag" / "write_bag.mjs").string() + "' '" +
                          spec_path.string() + "' '" + mcap.string() + "' 2>/dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

inline std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = bytes[i] << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

inline Spec bytes_json(const std::vector<std::uint8_t>& b) { return Spec{{"$base64", base64(b)}}; }

inline Spec stamp_json(std::int64_t t_ns) {
  return Spec{{"sec", t_ns / 1000000000LL}, {"nanosec", t_ns % 1000000000LL}};
}
inline Spec header_json(std::int64_t t_ns, const std::string& frame) {
  return Spec{{"stamp", stamp_json(t_ns)}, {"frame_id", frame}};
}
inline Spec vec3_json(const Eigen::Vector3d& v) {
  return Spec{{"x", v.x()}, {"y", v.y()}, {"z", v.z()}};
}
inline Spec quat_json(const Eigen::Quaterniond& q) {
  return Spec{{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
inline Spec transform_json(std::int64_t t_ns, const std::string& parent, const std::string& child,
                           const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  return Spec{{"header", header_json(t_ns, parent)},
              {"child_frame_id", child},
              {"transform", {{"translation", vec3_json(p)}, {"rotation", quat_json(q)}}}};
}

inline void add_message(Spec& spec, const std::string& topic, const std::string& type,
                        std::int64_t log_time_ns, Spec msg) {
  spec["messages"].push_back(Spec{{"topic", topic},
                                  {"type", type},
                                  {"log_time_ns", std::to_string(log_time_ns)},
                                  {"msg", std::move(msg)}});
}

inline Spec new_spec(const std::string& compression, std::size_t chunk_size = 1 << 20) {
  return Spec{
      {"compression", compression}, {"chunk_size", chunk_size}, {"messages", Spec::array()}};
}

}  // namespace tasc::test
