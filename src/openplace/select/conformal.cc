#include "openplace/select/conformal.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "openplace/util/error.h"

namespace openplace {

ConformalMethod ParseConformalMethod(const std::string& name) {
  if (name == "acp") return ConformalMethod::kAcp;
  if (name == "cp") return ConformalMethod::kCp;
  if (name == "top1") return ConformalMethod::kTop1;
  throw Error("unknown method '" + name + "' (acp, cp or top1)");
}

std::string ConformalMethodName(ConformalMethod method) {
  switch (method) {
    case ConformalMethod::kAcp: return "acp";
    case ConformalMethod::kCp: return "cp";
    case ConformalMethod::kTop1: return "top1";
  }
  return "?";
}

Coverage ParseCoverage(const std::string& name) {
  if (name == "all") return Coverage::kAll;
  if (name == "any") return Coverage::kAny;
  throw Error("unknown coverage '" + name + "' (all or any)");
}

std::string CoverageName(Coverage coverage) { return coverage == Coverage::kAll ? "all" : "any"; }

std::vector<int> RankOrder(const std::vector<double>& scores) {
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[size_t(a)] > scores[size_t(b)]; });
  return order;
}

std::vector<double> CumulativeScores(const std::vector<double>& scores, const std::vector<int>& order) {
  std::vector<double> cumulative(order.size());
  double sum = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    sum += scores[size_t(order[k])];
    cumulative[k] = sum;
  }
  return cumulative;
}

namespace {

void CheckTruth(const std::vector<double>& scores, const std::vector<int>& truth) {
  Require(!scores.empty(), "conformal: a sample has no rooms");
  Require(!truth.empty(), "conformal: a calibration sample has no true room");
  for (const int t : truth) {
    Require(t >= 0 && size_t(t) < scores.size(),
            "conformal: true room index " + std::to_string(t) + " is outside the " + std::to_string(scores.size()) + " scores");
  }
}

}  // namespace

double AcpNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage,
                        bool randomized, double u) {
  CheckTruth(scores, truth);
  const std::vector<int> order = RankOrder(scores);
  std::vector<size_t> rank(scores.size());
  for (size_t k = 0; k < order.size(); ++k) rank[size_t(order[k])] = k;
  // Eq. (6): the rank of the last (all) or first (any) true room in pi.
  size_t k = coverage == Coverage::kAll ? 0 : scores.size() - 1;
  for (const int t : truth) k = coverage == Coverage::kAll ? std::max(k, rank[size_t(t)]) : std::min(k, rank[size_t(t)]);
  const std::vector<double> cumulative = CumulativeScores(scores, order);
  if (!randomized) return cumulative[k];
  const double before = k == 0 ? 0.0 : cumulative[k - 1];
  return before + u * scores[size_t(order[k])];
}

double CpNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage) {
  CheckTruth(scores, truth);
  double value = coverage == Coverage::kAll ? -kInfiniteQuantile : kInfiniteQuantile;
  for (const int t : truth) {
    const double s = 1.0 - scores[size_t(t)];
    value = coverage == Coverage::kAll ? std::max(value, s) : std::min(value, s);
  }
  return value;
}

int MinimumCalibrationSize(double alpha) {
  // ceil((n + 1)(1 - alpha)) <= n  <=>  n >= (1 - alpha) / alpha, up to rounding.
  for (int n = 0; n < 100000000; ++n) {
    if (std::ceil((n + 1) * (1.0 - alpha) - 1e-12) <= n) return n;
  }
  return 100000000;
}

double ConformalQuantile(std::vector<double> calibration_scores, double alpha) {
  Require(alpha > 0 && alpha < 1, "conformal: alpha must be in (0, 1)");
  const size_t n = calibration_scores.size();
  // Eq. (8): rank ceil((n + 1)(1 - alpha)); the epsilon keeps exact products
  // such as (99 + 1) * 0.9 = 90 from rounding up to 91.
  const double rank = std::ceil(double(n + 1) * (1.0 - alpha) - 1e-12);
  if (rank > double(n) || n == 0) return kInfiniteQuantile;
  const size_t index = size_t(std::max(1.0, rank)) - 1;
  std::nth_element(calibration_scores.begin(), calibration_scores.begin() + index, calibration_scores.end());
  return calibration_scores[index];
}

std::vector<int> AcpSet(const std::vector<double>& scores, double q_hat, bool randomized, double u) {
  const std::vector<int> order = RankOrder(scores);
  if (order.empty()) return {};
  const std::vector<double> cumulative = CumulativeScores(scores, order);
  size_t size = order.size();
  if (!randomized) {
    // Eq. (12): k = sup{k' : s_k' <= q_hat} + 1, capped at n.
    size_t k = 0;
    while (k < order.size() && cumulative[k] <= q_hat) ++k;
    size = std::min(order.size(), k + 1);
  } else {
    size_t k = 0;
    while (k < order.size() && (k == 0 ? 0.0 : cumulative[k - 1]) + u * scores[size_t(order[k])] <= q_hat) ++k;
    size = k;  // may be empty, as in APS: forcing a room would make the coverage conservative
  }
  return std::vector<int>(order.begin(), order.begin() + long(size));
}

std::vector<int> CpSet(const std::vector<double>& scores, double q_hat) {
  std::vector<int> set;
  for (const int y : RankOrder(scores)) {
    if (1.0 - scores[size_t(y)] <= q_hat) set.push_back(y);
  }
  return set;
}

std::vector<int> Top1Set(const std::vector<double>& scores) {
  if (scores.empty()) return {};
  return {RankOrder(scores).front()};
}

std::vector<int> PredictionSet(ConformalMethod method, const std::vector<double>& scores, double q_hat,
                               bool randomized, double u) {
  switch (method) {
    case ConformalMethod::kAcp: return AcpSet(scores, q_hat, randomized, u);
    case ConformalMethod::kCp: return CpSet(scores, q_hat);
    case ConformalMethod::kTop1: return Top1Set(scores);
  }
  return {};
}

double Nonconformity(ConformalMethod method, const std::vector<double>& scores, const std::vector<int>& truth,
                     Coverage coverage, bool randomized, double u) {
  Require(method != ConformalMethod::kTop1, "conformal: top-1 has no non-conformity score");
  return method == ConformalMethod::kAcp ? AcpNonconformity(scores, truth, coverage, randomized, u)
                                         : CpNonconformity(scores, truth, coverage);
}

bool Covers(const std::vector<int>& set, const std::vector<int>& truth, Coverage coverage) {
  const auto in = [&](int t) { return std::find(set.begin(), set.end(), t) != set.end(); };
  if (coverage == Coverage::kAll) return std::all_of(truth.begin(), truth.end(), in);
  return std::any_of(truth.begin(), truth.end(), in);
}

double SetIoU(const std::vector<int>& a, const std::vector<int>& b) {
  if (a.empty() && b.empty()) return 1.0;
  size_t inter = 0;
  for (const int x : a) inter += std::find(b.begin(), b.end(), x) != b.end() ? 1 : 0;
  std::vector<int> uni = a;
  for (const int x : b) {
    if (std::find(a.begin(), a.end(), x) == a.end()) uni.push_back(x);
  }
  return double(inter) / double(uni.size());
}

}  // namespace openplace
