#include "tasc/scene/constraint_json.hpp"

#include <cmath>

#include "tasc/core/error.hpp"

namespace tasc {

namespace {

// One number of a triple. The range is checked before any integer conversion: casting 1e88 to
// an integer is undefined (found by fuzzing).
int triple_number(const Json& e, const std::string& source, const std::string& field,
                  bool accept_floats) {
  if (e.is_number_integer()) {
    if (e.is_number_unsigned())
      return e.get<unsigned long long>() <= 10 ? static_cast<int>(e.get<unsigned long long>())
                                               : 100;
    const long long x = e.get<long long>();
    return x >= -10 && x <= 10 ? static_cast<int>(x) : 100;  // 100: outside every valid range below
  }
  if (accept_floats && e.is_number_float()) {
    const double x = e.get<double>();
    if (std::abs(x) <= 10 && x == std::trunc(x)) return static_cast<int>(x);
    if (!(std::abs(x) <= 10) && std::isfinite(x)) return 100;
  }
  throw InputError(source, field, "expected integers in [i, j, s]");
}

}  // namespace

std::vector<AxisConstraint> constraints_from_json(const Json& list, const std::string& source,
                                                  const std::string& where,
                                                  const ConstraintListOptions& options) {
  if (!list.is_array()) throw InputError(source, where, "expected a list of [i, j, s] triples");
  if (list.size() > 3)
    throw InputError(source, where,
                     "more than 3 constraints (" + std::to_string(list.size()) + ")");
  std::vector<AxisConstraint> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string field = where + "/" + std::to_string(k);
    const Json& t = list[k];
    if (!t.is_array() || t.size() != 3)
      throw InputError(source, field, "expected a triple [i, j, s]");
    int v[3];
    for (std::size_t c = 0; c < 3; ++c) {
      v[c] = triple_number(t[c], source, field + "/" + std::to_string(c),
                           options.accept_integral_floats);
    }
    // Messages show the number as written (v holds 100 for anything beyond +-10).
    if (v[0] < 0 || v[0] > 2)
      throw InputError(source, field + "/0", "actor axis index " + t[0].dump() + " outside 0..2");
    if (v[1] < 0 || v[1] > 2)
      throw InputError(source, field + "/1", "target axis index " + t[1].dump() + " outside 0..2");
    if (v[2] != 1 && v[2] != -1)
      throw InputError(source, field + "/2", "sign must be +1 or -1, got " + t[2].dump());
    for (const AxisConstraint& prev : out) {
      if (prev.actor_axis == v[0] && prev.target_axis == v[1]) {
        throw InputError(source, field,
                         "the axis pair (" + std::to_string(v[0]) + ", " + std::to_string(v[1]) +
                             ") is constrained twice");
      }
    }
    out.push_back({v[0], v[1], v[2]});
  }
  return out;
}

OrderedJson constraints_to_json(const std::vector<AxisConstraint>& constraints) {
  OrderedJson cs = OrderedJson::array();
  for (const AxisConstraint& c : constraints)
    cs.push_back(OrderedJson::array({c.actor_axis, c.target_axis, c.sign}));
  return cs;
}

}  // namespace tasc
