#include "openplace/select/temperature.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "openplace/util/error.h"

namespace openplace {

namespace {

void CheckInput(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth) {
  Require(!similarities.empty(), "temperature: no samples");
  Require(similarities.size() == truth.size(), "temperature: " + std::to_string(similarities.size()) +
                                                   " similarity rows but " + std::to_string(truth.size()) + " truths");
  for (size_t i = 0; i < similarities.size(); ++i) {
    const std::string where = "temperature: sample " + std::to_string(i);
    Require(!truth[i].empty(), where + " has no right entry");
    for (const double s : similarities[i]) Require(std::isfinite(s), where + " has a non-finite similarity");
    for (const int t : truth[i]) {
      Require(t >= 0 && size_t(t) < similarities[i].size(), where + ": right entry " + std::to_string(t) +
                                                                " is outside its " +
                                                                std::to_string(similarities[i].size()) + " entries");
    }
  }
}

double Nll(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth,
           double logit_scale) {
  double total = 0;
  std::vector<char> is_right;
  for (size_t i = 0; i < similarities.size(); ++i) {
    const std::vector<double>& s = similarities[i];
    is_right.assign(s.size(), 0);
    for (const int t : truth[i]) is_right[size_t(t)] = 1;  // a set: repeats count once
    // Log-sum-exp over the right and the wrong entries, the maximum taken out.
    const double minus_inf = -std::numeric_limits<double>::infinity();
    double max_right = minus_inf, max_wrong = minus_inf;
    for (size_t j = 0; j < s.size(); ++j) {
      double& m = is_right[j] ? max_right : max_wrong;
      m = std::max(m, logit_scale * s[j]);
    }
    if (max_wrong == minus_inf) continue;  // every entry is right: p = 1
    double sum_right = 0, sum_wrong = 0;
    for (size_t j = 0; j < s.size(); ++j) {
      if (is_right[j]) {
        sum_right += std::exp(logit_scale * s[j] - max_right);
      } else {
        sum_wrong += std::exp(logit_scale * s[j] - max_wrong);
      }
    }
    // -log P(right) = log(1 + P(wrong) / P(right)) = softplus(d): accurate even
    // when P(wrong) is tiny, where logsumexp(all) - logsumexp(right) would
    // cancel to rounding noise and flatten the NLL at large T.
    const double d = (max_wrong + std::log(sum_wrong)) - (max_right + std::log(sum_right));
    total += d > 0 ? d + std::log1p(std::exp(-d)) : std::log1p(std::exp(d));
  }
  return total / double(similarities.size());
}

}  // namespace

double MeanNll(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth,
               double logit_scale) {
  CheckInput(similarities, truth);
  return Nll(similarities, truth, logit_scale);
}

double FitLogitScale(const std::vector<std::vector<double>>& similarities, const std::vector<std::vector<int>>& truth,
                     double lo, double hi) {
  CheckInput(similarities, truth);
  Require(lo > 0 && std::isfinite(hi) && lo <= hi, "temperature: the search range must satisfy 0 < lo <= hi");
  const auto nll = [&](double log_t) { return Nll(similarities, truth, std::exp(log_t)); };
  const double a0 = std::log(lo), b0 = std::log(hi);
  // A grid over log T finds the basin of the global minimum ...
  const int kGrid = 200;
  const auto grid = [&](int j) { return j == kGrid - 1 ? b0 : a0 + (b0 - a0) * j / (kGrid - 1); };
  int best = 0;
  double best_nll = nll(grid(0));
  for (int j = 1; j < kGrid; ++j) {
    const double v = nll(grid(j));
    if (v < best_nll) {
      best = j;
      best_nll = v;
    }
  }
  // ... and golden-section search between its neighbours refines it: a
  // width of log(1 + 1e-6) in log T is a relative precision of 1e-6 in T.
  const double kInvPhi = (std::sqrt(5.0) - 1) / 2;
  double a = grid(std::max(0, best - 1)), b = grid(std::min(kGrid - 1, best + 1));
  double c = b - kInvPhi * (b - a), d = a + kInvPhi * (b - a);
  double fc = nll(c), fd = nll(d);
  while (b - a > std::log1p(1e-6)) {
    if (fc <= fd) {  // the minimum is in [a, d]
      b = d;
      d = c;
      fd = fc;
      c = b - kInvPhi * (b - a);
      fc = nll(c);
    } else {  // in [c, b]
      a = c;
      c = d;
      fc = fd;
      d = a + kInvPhi * (b - a);
      fd = nll(d);
    }
  }
  const double refined = (a + b) / 2;
  // Golden section assumes one minimum in [a, b]; never return worse than the grid.
  const double log_t = nll(refined) <= best_nll ? refined : grid(best);
  return std::clamp(std::exp(log_t), lo, hi);
}

}  // namespace openplace
