#include "tasc/core/json_io.hpp"

#include <cmath>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"

namespace tasc {

namespace {
// Rejects nesting deeper than max_depth by scanning brackets outside strings.
void check_depth(const std::string& text, const std::string& source, int max_depth) {
  int depth = 0;
  bool in_string = false, escape = false;
  for (char c : text) {
    if (in_string) {
      if (escape)
        escape = false;
      else if (c == '\\')
        escape = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        throw InputError(source, "", "JSON nested deeper than " + std::to_string(max_depth));
      }
    } else if (c == ']' || c == '}')
      --depth;
  }
}
}  // namespace

Json parse_json(const std::string& text, const std::string& source, int max_depth) {
  if (text.size() > kMaxJsonBytes) {
    throw InputError(
        source, "size",
        "JSON larger than the limit of " + std::to_string(kMaxJsonBytes >> 20) + " MiB");
  }
  check_depth(text, source, max_depth);
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw InputError(source, "byte " + std::to_string(e.byte), "invalid JSON");
  } catch (const Json::out_of_range& e) {  // a number nlohmann cannot hold (1e999)
    throw InputError(source, "number", std::string("invalid JSON: ") + e.what());
  } catch (const Json::exception& e) {
    throw InputError(source, "", std::string("invalid JSON: ") + e.what());
  }
}

Json read_json_file(const std::filesystem::path& path, int max_depth) {
  return parse_json(read_text_file(path), path.string(), max_depth);
}

void write_json_file(const std::filesystem::path& path, const OrderedJson& j) {
  write_file_atomically(path, j.dump(2) + "\n");
}

const Json& require(const Json& parent, const std::string& key, const std::string& source,
                    const std::string& where) {
  if (!parent.is_object())
    throw InputError(source, where.empty() ? "/" : where, "expected an object");
  auto it = parent.find(key);
  if (it == parent.end()) throw InputError(source, where + "/" + key, "missing field");
  return *it;
}

double require_number(const Json& parent, const std::string& key, const std::string& source,
                      const std::string& where) {
  const Json& v = require(parent, key, source, where);
  if (!v.is_number()) throw InputError(source, where + "/" + key, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(source, where + "/" + key, "expected a finite number");
  return d;
}

std::string require_string(const Json& parent, const std::string& key, const std::string& source,
                           const std::string& where) {
  const Json& v = require(parent, key, source, where);
  if (!v.is_string()) throw InputError(source, where + "/" + key, "expected a string");
  return v.get<std::string>();
}

Eigen::MatrixXd require_matrix(const Json& value, int rows, int cols, const std::string& source,
                               const std::string& where) {
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  Eigen::MatrixXd m(rows, cols);
  auto number_at = [&](const Json& e, const std::string& at) {
    if (!e.is_number()) throw InputError(source, at, "expected a number in a " + shape + " matrix");
    const double d = e.get<double>();
    if (!std::isfinite(d)) throw InputError(source, at, "expected a finite number");
    return d;
  };
  if (!value.is_array()) throw InputError(source, where, "expected a " + shape + " matrix (list)");
  if (value.size() == static_cast<std::size_t>(rows * cols) && !value.empty() &&
      !value[0].is_array()) {
    for (int i = 0; i < rows * cols; ++i)
      m(i / cols, i % cols) =
          number_at(value[static_cast<std::size_t>(i)], where + "/" + std::to_string(i));
    return m;
  }
  if (value.size() != static_cast<std::size_t>(rows)) {
    throw InputError(
        source, where,
        "expected a " + shape + " matrix, got " + std::to_string(value.size()) + " rows");
  }
  for (int r = 0; r < rows; ++r) {
    const Json& row = value[static_cast<std::size_t>(r)];
    const std::string at = where + "/" + std::to_string(r);
    if (!row.is_array() || row.size() != static_cast<std::size_t>(cols)) {
      throw InputError(source, at, "expected a row of " + std::to_string(cols) + " numbers");
    }
    for (int c = 0; c < cols; ++c)
      m(r, c) = number_at(row[static_cast<std::size_t>(c)], at + "/" + std::to_string(c));
  }
  return m;
}

OrderedJson to_json(const Eigen::MatrixXd& m) {
  OrderedJson rows = OrderedJson::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    OrderedJson row = OrderedJson::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

OrderedJson to_json_vector(const Eigen::VectorXd& v) {
  OrderedJson a = OrderedJson::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

}  // namespace tasc
