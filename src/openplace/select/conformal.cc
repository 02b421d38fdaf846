#include "openplace/select/conformal.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"

namespace openplace {

namespace {
constexpr EnumName<ConformalMethod> kConformalMethodNames[] = {{ConformalMethod::kAcp, "acp"},
                                                               {ConformalMethod::kRaps, "raps"},
                                                               {ConformalMethod::kCp, "cp"},
                                                               {ConformalMethod::kTop1, "top1"}};
constexpr EnumName<SetKind> kSetKindNames[] = {
    {SetKind::kConservative, "conservative"}, {SetKind::kRandomized, "randomized"}, {SetKind::kTight, "tight"}};
}  // namespace

SetKind ParseSetKind(const std::string& name) { return ParseEnumName<SetKind>(kSetKindNames, name, "kind of set"); }

std::string SetKindName(SetKind kind) { return std::string(NameOfEnum<SetKind>(kSetKindNames, kind)); }

ConformalMethod ParseConformalMethod(const std::string& name) {
  return ParseEnumName<ConformalMethod>(kConformalMethodNames, name, "method");
}

std::string ConformalMethodName(ConformalMethod method) {
  return std::string(NameOfEnum<ConformalMethod>(kConformalMethodNames, method));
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
    Require(t >= 0 && size_t(t) < scores.size(), "conformal: true room index " + std::to_string(t) +
                                                     " is outside the " + std::to_string(scores.size()) + " scores");
  }
}

// Eq. (6): the rank (0-based position in pi) of the last (all) or first (any)
// true room.
size_t TrueRank(const std::vector<int>& order, const std::vector<int>& truth, Coverage coverage) {
  std::vector<size_t> rank(order.size());
  for (size_t k = 0; k < order.size(); ++k) rank[size_t(order[k])] = k;
  size_t k = coverage == Coverage::kAll ? 0 : order.size() - 1;
  for (const int t : truth)
    k = coverage == Coverage::kAll ? std::max(k, rank[size_t(t)]) : std::min(k, rank[size_t(t)]);
  return k;
}

void CheckRaps(const RapsParams& params) {
  Require(params.lambda >= 0 && std::isfinite(params.lambda), "conformal: RAPS lambda must be finite and >= 0");
  Require(params.k_reg >= 0, "conformal: RAPS k_reg must be >= 0");
}

// RAPS: lambda * (o - k_reg)^+ for the room at 0-based rank k (o = k + 1).
double RapsPenalty(const RapsParams& params, size_t k) {
  return params.lambda * double(std::max<long>(0, long(k) + 1 - long(params.k_reg)));
}

}  // namespace

double AcpNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage,
                        bool randomized, double u) {
  CheckTruth(scores, truth);
  const std::vector<int> order = RankOrder(scores);
  const size_t k = TrueRank(order, truth, coverage);
  const std::vector<double> cumulative = CumulativeScores(scores, order);
  if (!randomized) return cumulative[k];
  const double before = k == 0 ? 0.0 : cumulative[k - 1];
  return before + u * scores[size_t(order[k])];
}

double RapsNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage,
                         const RapsParams& params, bool randomized, double u) {
  CheckTruth(scores, truth);
  CheckRaps(params);
  const std::vector<int> order = RankOrder(scores);
  const size_t k = TrueRank(order, truth, coverage);
  const std::vector<double> cumulative = CumulativeScores(scores, order);
  // E(x, y, u) = rho_x(y) + u * pi_x(y) + lambda * (o_x(y) - k_reg)^+; u = 1 when not randomised.
  const double base = randomized ? (k == 0 ? 0.0 : cumulative[k - 1]) + u * scores[size_t(order[k])] : cumulative[k];
  return base + RapsPenalty(params, k);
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

namespace {
// Running sums of one clustering for the variance of a growing prefix:
// sum_g (c_g - m_g p)^2 = S2 - 2 p S1 + p^2 M2 with S2 = sum c_g^2,
// S1 = sum c_g m_g and M2 = sum m_g^2.
// Group ids are renumbered 0..G-1 (a file's ids can be any non-negative
// integers; their size never decides an allocation).
struct ClusterSums {
  std::vector<size_t> dense;  // per sample, its group's number
  std::vector<double> size, count;
  double s2 = 0, s1 = 0, m2 = 0;
  explicit ClusterSums(const std::vector<int>& group) {
    for (const int g : group) Require(g >= 0, "conformal: group ids must be >= 0");
    std::vector<int> ids = group;
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    size.assign(ids.size(), 0.0);
    count.assign(ids.size(), 0.0);
    for (const int g : group) {
      dense.push_back(size_t(std::lower_bound(ids.begin(), ids.end(), g) - ids.begin()));
      size[dense.back()] += 1;
    }
    for (const double m : size) m2 += m * m;
  }
  void Add(size_t sample) {
    double& c = count[dense[sample]];
    s2 += 2 * c + 1;
    s1 += size[dense[sample]];
    c += 1;
  }
  double SquaredDeviations(double p) const { return std::max(0.0, s2 - 2 * p * s1 + p * p * m2); }
};
}  // namespace

std::vector<double> CoverageLowerBounds(const std::vector<double>& sorted_scores, const std::vector<int>& instruction,
                                        const std::vector<int>& building, double z) {
  const size_t n = sorted_scores.size();
  Require(instruction.size() == n && building.size() == n,
          "conformal: one instruction and one building per calibration score");
  Require(std::isfinite(z) && z >= 0, "conformal: the confidence margin must be finite and >= 0");
  Require(std::is_sorted(sorted_scores.begin(), sorted_scores.end()), "conformal: calibration scores must be sorted");
  ClusterSums by_instruction(instruction), by_building(building);
  // The small-sample factor G / (G - 1) of each clustering (G clusters): one
  // instruction or one building says nothing about new ones (no finite bound).
  const auto factor = [](size_t groups) {
    return groups > 1 ? double(groups) / double(groups - 1) : std::numeric_limits<double>::infinity();
  };
  const double f_instruction = factor(by_instruction.size.size()), f_building = factor(by_building.size.size()),
               f_pairs = factor(n);
  std::vector<double> out(n);
  const double nn = double(n);
  for (size_t k = 1; k <= n; ++k) {
    by_instruction.Add(k - 1);
    by_building.Add(k - 1);
    double margin = 0;  // z = 0 is Eq. (8) exactly, even for a single group
    if (z > 0) {
      const double p = double(k) / nn;
      const double pairs = f_pairs * p * (1 - p) / nn;
      const double two_way =
          (f_instruction * by_instruction.SquaredDeviations(p) + f_building * by_building.SquaredDeviations(p)) /
              (nn * nn) -
          pairs;
      margin = z * std::sqrt(std::max(two_way, pairs));
      if (std::isnan(margin)) margin = std::numeric_limits<double>::infinity();
    }
    const double bound = double(k) / (nn + 1) - margin;
    // The running maximum: the first k that reaches a level is the same, and
    // the bounds become sorted, so a query finds it by binary search.
    out[k - 1] = k == 1 ? bound : std::max(out[k - 2], bound);
  }
  return out;
}

double ConfidentQuantile(const std::vector<double>& sorted_scores, const std::vector<double>& lower_bounds,
                         double alpha) {
  Require(alpha > 0 && alpha < 1, "conformal: alpha must be in (0, 1)");
  Require(lower_bounds.size() == sorted_scores.size(), "conformal: one lower bound per calibration score");
  // The same epsilon as ConformalQuantile, so that z = 0 gives its rank.
  const double target = (1.0 - alpha) - 1e-12 / double(sorted_scores.size() + 1);
  const auto it = std::lower_bound(lower_bounds.begin(), lower_bounds.end(), target);
  return it == lower_bounds.end() ? kInfiniteQuantile : sorted_scores[size_t(it - lower_bounds.begin())];
}

double NormalQuantile(double confidence) {
  Require(confidence >= 0.5 && confidence < 1, "conformal: the confidence must be in [0.5, 1)");
  // Bisection on the normal CDF 0.5 erfc(-z / sqrt 2): exact to double
  // rounding, and called once per calibration file.
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < confidence ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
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

std::vector<int> RapsSet(const std::vector<double>& scores, double q_hat, const RapsParams& params, bool randomized,
                         double u) {
  CheckRaps(params);
  const std::vector<int> order = RankOrder(scores);
  const std::vector<double> cumulative = CumulativeScores(scores, order);
  // The penalised score at rank k; non-decreasing in k (for scores >= 0), so
  // the rooms whose score is <= q_hat are a prefix of pi.
  const auto score = [&](size_t k) {
    const double base = randomized ? (k == 0 ? 0.0 : cumulative[k - 1]) + u * scores[size_t(order[k])] : cumulative[k];
    return base + RapsPenalty(params, k);
  };
  size_t k = 0;
  while (k < order.size() && score(k) <= q_hat) ++k;
  // As Eq. (12), the non-randomised set keeps the room that crosses q_hat.
  const size_t size = randomized ? k : std::min(order.size(), k + 1);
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

std::vector<int> PredictionSet(ConformalMethod method, const std::vector<double>& scores, double q_hat, bool randomized,
                               double u, const RapsParams& raps) {
  switch (method) {
    case ConformalMethod::kAcp:
      return AcpSet(scores, q_hat, randomized, u);
    case ConformalMethod::kRaps:
      return RapsSet(scores, q_hat, raps, randomized, u);
    case ConformalMethod::kCp:
      return CpSet(scores, q_hat);
    case ConformalMethod::kTop1:
      return Top1Set(scores);
  }
  return {};
}

double Nonconformity(ConformalMethod method, const std::vector<double>& scores, const std::vector<int>& truth,
                     Coverage coverage, bool randomized, double u, const RapsParams& raps) {
  switch (method) {
    case ConformalMethod::kAcp:
      return AcpNonconformity(scores, truth, coverage, randomized, u);
    case ConformalMethod::kRaps:
      return RapsNonconformity(scores, truth, coverage, raps, randomized, u);
    case ConformalMethod::kCp:
      return CpNonconformity(scores, truth, coverage);
    case ConformalMethod::kTop1:
      break;
  }
  throw Error("conformal: top-1 has no non-conformity score");
}

namespace {
// A kind of set as the (randomized, u) of the functions above: tight is the randomised rule at u = 0.
bool UsesRandomisedRule(SetKind kind) { return kind != SetKind::kConservative; }
double RuleU(SetKind kind, double u) { return kind == SetKind::kTight ? 0.0 : u; }
}  // namespace

std::vector<int> PredictionSet(ConformalMethod method, const std::vector<double>& scores, double q_hat, SetKind kind,
                               double u, const RapsParams& raps) {
  return PredictionSet(method, scores, q_hat, UsesRandomisedRule(kind), RuleU(kind, u), raps);
}

double Nonconformity(ConformalMethod method, const std::vector<double>& scores, const std::vector<int>& truth,
                     Coverage coverage, SetKind kind, double u, const RapsParams& raps) {
  return Nonconformity(method, scores, truth, coverage, UsesRandomisedRule(kind), RuleU(kind, u), raps);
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
