#pragma once
// The message definitions the CDR decoder knows without a schema in the bag (docs/formats.md,
// "ROS 2 bags": the types). One table, defined once in message_definitions.cpp.
#include <string>
#include <vector>

namespace tasc {

struct BuiltinDefinition {
  std::string type;  // "pkg/msg/Type"
  std::string text;  // .msg text with its nested types in "MSG:" sections
};
const std::vector<BuiltinDefinition>& builtin_message_definitions();

}  // namespace tasc
