#pragma once
// The axis-constraint list [[actor_axis, target_axis, sign], ...] as JSON. One reader and one
// writer for the three places it appears: graph.json edges, scene.json ground-truth relations and
// VLM constraint replies (docs/formats.md).
#include <string>
#include <vector>

#include "tasc/core/json_io.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct ConstraintListOptions {
  // Models write 1.0 for 1: accept a number with an integral value. Our own files hold integers.
  bool accept_integral_floats = false;
};

// Reads and checks a constraint list: a list of at most 3 triples, axis indices 0..2, sign +1 or
// -1, no axis pair twice. Errors are InputError(source, pointer), the pointer naming the list
// (`where`), the triple (`where/k`) or the number (`where/k/c`) at fault.
std::vector<AxisConstraint> constraints_from_json(const Json& list, const std::string& source,
                                                  const std::string& where,
                                                  const ConstraintListOptions& options = {});

// [[i, j, s], ...], in order.
OrderedJson constraints_to_json(const std::vector<AxisConstraint>& constraints);

}  // namespace tasc
