#pragma once
// Temperature (logit scale) fitting: the T for which p_i = softmax(T * s_i)
// best explains the right entries of labelled samples, by maximum likelihood.
#include <vector>

namespace openplace {

// Mean over samples of -log(sum_{r in truth[i]} p_ir), p_i = softmax(T *
// similarities[i]): a sample with several right entries counts the
// probability that the answer is one of them (repeated indices count once).
// Throws Error for empty input, mismatched sizes, an empty truth or an index
// outside its sample.
double MeanNll(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth,
               double logit_scale);

// The T in [lo, hi] that minimises MeanNll. The NLL is convex in T with one
// right entry per sample but not in general with several, so a log-spaced
// grid finds the basin and golden-section search in log T refines it to a
// relative precision of 1e-6. Throws Error as MeanNll, or unless 0 < lo <= hi.
double FitLogitScale(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth,
                     double lo = 0.01, double hi = 1000);

}  // namespace openplace
