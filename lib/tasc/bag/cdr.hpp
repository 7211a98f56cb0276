#pragma once
// CDR (OMG XCDR1, the ROS 2 default "cdr" serialisation) decoding driven by ROS 2 message
// definitions (.msg text). A payload starts with a 4-byte encapsulation header: 00 01 = plain CDR
// little endian, 00 00 = big endian; anything else (XCDR2, parameter lists) is refused as an
// unsupported encoding. Primitives are aligned to their size (8 at most) from the byte after the
// header; strings are a uint32 length counting the NUL, then the bytes; sequences a uint32
// count; fixed arrays no count. Nested messages are inlined.
//
// The decoder only knows the types whose definitions it holds (message_definitions.cpp, built in:
// the rosbag2 sqlite3 storage before Iron carries no definitions). Unknown types are reported by
// has_message_definition() == false so that callers list and skip them, never guess.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace tasc {

// A decoded value: a primitive, a string, an array, or a message (ordered fields).
// Integers keep their signedness; float32 values are widened to double exactly.
struct MsgValue {
  enum class Kind { kBool, kInt, kUInt, kFloat, kString, kBytes, kArray, kMessage };
  Kind kind = Kind::kMessage;
  bool b = false;
  std::int64_t i = 0;
  std::uint64_t u = 0;
  double f = 0.0;
  std::string s;                    // kString
  std::vector<std::uint8_t> bytes;  // kBytes: uint8 / byte / char arrays and sequences
  std::vector<MsgValue> items;      // kArray
  std::vector<std::pair<std::string, MsgValue>> fields;  // kMessage, in definition order

  // Field of a message; throws std::out_of_range when absent (definitions are ours: a bug).
  const MsgValue& operator[](const std::string& name) const;
  double as_double() const;  // kFloat, kInt or kUInt
};
// Exact equality: doubles compared bit for bit.
bool operator==(const MsgValue& a, const MsgValue& b);
inline bool operator!=(const MsgValue& a, const MsgValue& b) { return !(a == b); }
// JSON-like one-line text (for messages and tests).
std::string to_text(const MsgValue& v);

// Thrown for a payload that does not match its definition. `field` is the dotted field path,
// `problem` what went wrong; callers wrap it into an InputError naming file, topic and index.
struct CdrError {
  std::string field;
  std::string problem;
};

// Normalised type name: "pkg/msg/Type" (accepts "pkg/Type").
std::string normalise_type_name(const std::string& type);
bool has_message_definition(const std::string& type);
// Every type the decoder knows (sorted).
std::vector<std::string> known_message_types();

// Decodes one CDR payload of `type` (throws CdrError). Trailing bytes beyond the 4-byte
// alignment padding writers add are an error: they mean the definition does not fit.
MsgValue decode_cdr(const std::string& type, const std::uint8_t* data, std::size_t size);

// Parses a .msg definition set: the main type's text followed by "===...\nMSG: pkg/Type" sections,
// as MCAP ros2msg schemas store it. Adds the types to a registry private to the caller.
struct MsgRegistry;
std::shared_ptr<MsgRegistry> parse_msg_definitions(const std::string& main_type,
                                                   const std::string& text);
MsgValue decode_cdr(const MsgRegistry& registry, const std::string& type, const std::uint8_t* data,
                    std::size_t size);

}  // namespace tasc
