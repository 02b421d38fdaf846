#include "openplace/eval/hungarian.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "openplace/util/random.h"

namespace openplace {
namespace {

double Cost(const std::vector<std::vector<double>>& c, const std::vector<int>& a) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] >= 0) s += c[i][a[i]];
  return s;
}

TEST(Hungarian, MatchesBruteForceOnRandomMatrices) {
  Rng rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + static_cast<int>(rng.Index(6)), cols = 1 + static_cast<int>(rng.Index(6));
    std::vector<std::vector<double>> c(rows, std::vector<double>(cols));
    for (auto& row : c)
      for (double& v : row) v = rng.Uniform(-1, 1);
    const std::vector<int> a = MinCostAssignment(c);
    // Brute force over permutations of the larger side.
    const int n = std::max(rows, cols);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < rows; ++i)
        if (perm[i] < cols) s += c[i][perm[i]];
      best = std::min(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_NEAR(Cost(c, a), best, 1e-9) << rows << "x" << cols;
    std::vector<int> used;
    for (int j : a)
      if (j >= 0) used.push_back(j);
    std::sort(used.begin(), used.end());
    EXPECT_EQ(std::adjacent_find(used.begin(), used.end()), used.end()) << "a column used twice";
  }
}

}  // namespace
}  // namespace openplace
