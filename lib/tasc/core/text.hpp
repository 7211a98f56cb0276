#pragma once
// Small text helpers shared by the modules that turn free-form names into identifiers and fill
// text templates.
#include <cstddef>
#include <map>
#include <string>

namespace tasc {

// An identifier from a free-form name: lower case ASCII letters and digits, runs of anything else
// become one '_' ("Wood Block (with peg)" -> "wood_block_with_peg"); "object" when nothing is left.
std::string identifier_from_name(const std::string& name);

// Replaces every {{key}} in `text` by its value; unknown keys are left as they are.
std::string fill_template(std::string text, const std::map<std::string, std::string>& values);

// Standard base64 (RFC 4648, with padding), for images sent inline to a server.
std::string base64_encode(const std::string& bytes);

// Lower-case hexadecimal, two digits per byte (digests: SHA-256 of profiles and cache keys).
std::string hex_lower(const unsigned char* bytes, std::size_t size);

}  // namespace tasc
