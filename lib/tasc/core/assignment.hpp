#pragma once
// Optimal one-to-one assignment (linear assignment problem), used wherever detections must be
// matched to names or to ground truth: perception (VLM names -> clusters), metrics (nodes ->
// true objects).
#include <vector>

namespace tasc {

// Minimises the summed cost over a one-to-one assignment of rows to columns (Hungarian method
// with potentials, O(n^3), rectangular input allowed); entries >= `forbidden` may not be used.
// Returns, per row, the assigned column or -1.
std::vector<int> optimal_assignment(const std::vector<std::vector<double>>& cost, double forbidden);

}  // namespace tasc
