#pragma once
// softmax over a vector of logits, shifted by the largest for stability.
#include <algorithm>
#include <cmath>
#include <vector>

namespace openplace {

inline void SoftmaxInPlace(std::vector<double>& logits) {
  if (logits.empty()) return;
  const double top = *std::max_element(logits.begin(), logits.end());
  double total = 0;
  for (double& l : logits) total += (l = std::exp(l - top));
  for (double& l : logits) l /= total;
}

}  // namespace openplace
