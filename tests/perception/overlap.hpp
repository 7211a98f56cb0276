#pragma once
// Matching grounded objects to ground-truth masks in the perception tests.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tasc/perception/grounding.hpp"

namespace tasc::test {

// The grounded object sharing most pixels with the truth mask (-1 when none shares any).
inline int best_overlap(const std::vector<GroundedObject>& objects, const ObjectMask& m) {
  int best = -1;
  std::size_t best_n = 0;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    std::size_t n = 0;
    for (std::uint32_t px : objects[k].pixels) n += m.mask[px] ? 1 : 0;
    if (n > best_n) {
      best_n = n;
      best = static_cast<int>(k);
    }
  }
  return best;
}

}  // namespace tasc::test
