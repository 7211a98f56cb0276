#pragma once
// JSON through nlohmann-json, with errors that name the file and the field (a JSON pointer).
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace tasc {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;  // for outputs: keys in insertion order

// Largest JSON text parsed (docs/formats.md, "Limits"): a parsed value takes ~16 bytes per
// element, so this bounds the tree to ~0.5 GB whatever the file holds.
inline constexpr std::size_t kMaxJsonBytes = std::size_t{64} << 20;

// Reads and parses a file; InputError on a missing file or a syntax error (with byte position).
// Nesting deeper than max_depth is rejected before it can exhaust the stack; a text longer than
// kMaxJsonBytes is InputError(source, "size", ...).
Json read_json_file(const std::filesystem::path& path, int max_depth = 64);
Json parse_json(const std::string& text, const std::string& source, int max_depth = 64);

// Writes `j` pretty-printed (indent 2) plus a newline, atomically.
void write_json_file(const std::filesystem::path& path, const OrderedJson& j);

// Field access that names what is wrong. `where` is the JSON pointer of `parent` ("/camera").
const Json& require(const Json& parent, const std::string& key, const std::string& source,
                    const std::string& where);
double require_number(const Json& parent, const std::string& key, const std::string& source,
                      const std::string& where);
std::string require_string(const Json& parent, const std::string& key, const std::string& source,
                           const std::string& where);
// A rows x cols matrix from nested lists [[...], ...] (or a flat list of rows*cols, row-major).
Eigen::MatrixXd require_matrix(const Json& value, int rows, int cols, const std::string& source,
                               const std::string& where);

OrderedJson to_json(const Eigen::MatrixXd& m);  // nested lists, row-major
OrderedJson to_json_vector(const Eigen::VectorXd& v);

}  // namespace tasc
