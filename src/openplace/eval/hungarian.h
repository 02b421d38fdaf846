#pragma once
#include <vector>

namespace openplace {

// Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^2 m)) of a
// rows x cols cost matrix; returns the column of each row or -1 when rows
// exceed columns. Written here because the sizes are small (rooms of a
// floor) and no Debian library offers it without a heavy dependency.
std::vector<int> MinCostAssignment(const std::vector<std::vector<double>>& cost);

}  // namespace openplace
