#include "openplace/select/conformal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

TEST(Conformal, KnownAnswers) {
  const std::vector<double> f = {0.2, 0.5, 0.3};  // pi = (1, 2, 0), cumulative 0.5, 0.8, 1.0
  EXPECT_EQ(RankOrder(f), (std::vector<int>{1, 2, 0}));
  EXPECT_DOUBLE_EQ(AcpNonconformity(f, {0}, Coverage::kAll), 1.0);
  EXPECT_DOUBLE_EQ(AcpNonconformity(f, {2}, Coverage::kAll), 0.8);
  EXPECT_DOUBLE_EQ(AcpNonconformity(f, {1, 2}, Coverage::kAll), 0.8);  // the last true room
  EXPECT_DOUBLE_EQ(AcpNonconformity(f, {0, 1}, Coverage::kAny), 0.5);  // the first true room
  EXPECT_NEAR(AcpNonconformity(f, {2}, Coverage::kAll, true, 0.5), 0.5 + 0.5 * 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(CpNonconformity(f, {0, 1}, Coverage::kAll), 0.8);
  EXPECT_DOUBLE_EQ(CpNonconformity(f, {0, 1}, Coverage::kAny), 0.5);
  // Eq. (12).
  EXPECT_EQ(AcpSet(f, 0.75), (std::vector<int>{1, 2}));  // s_1 = 0.5 <= 0.75 < s_2: keep the crossing room
  EXPECT_EQ(AcpSet(f, 0.4), (std::vector<int>{1}));
  EXPECT_EQ(AcpSet(f, 0.8), (std::vector<int>{1, 2, 0}));
  EXPECT_EQ(AcpSet(f, kInfiniteQuantile).size(), 3u);
  EXPECT_EQ(AcpSet(f, 0.75, true, 1.0), (std::vector<int>{1}));  // 0.5 <= .75, 0.5 + 0.3 > .75
  EXPECT_TRUE(AcpSet(f, 0.2, true, 0.9).empty());                // randomised APS may return nothing
  EXPECT_EQ(CpSet(f, 0.75), (std::vector<int>{1, 2}));           // 1 - f = .8, .5, .7
  EXPECT_EQ(Top1Set(f), std::vector<int>{1});
  EXPECT_THROW(AcpNonconformity(f, {}, Coverage::kAll), Error);
  EXPECT_THROW(AcpNonconformity(f, {3}, Coverage::kAll), Error);
}

TEST(Conformal, TightSetsScoreTheMassRankedAboveTheTrueRoom) {
  const std::vector<double> f = {0.2, 0.5, 0.3};  // pi = (1, 2, 0), cumulative 0.5, 0.8, 1.0
  const auto tight = [&](const std::vector<int>& truth, Coverage coverage,
                         ConformalMethod method = ConformalMethod::kAcp, const RapsParams& raps = {}) {
    return Nonconformity(method, f, truth, coverage, SetKind::kTight, 0.7, raps);  // u is not used
  };
  EXPECT_DOUBLE_EQ(tight({1}, Coverage::kAll), 0.0);
  EXPECT_DOUBLE_EQ(tight({0}, Coverage::kAll), 0.8);
  EXPECT_DOUBLE_EQ(tight({0, 2}, Coverage::kAny), 0.5);
  EXPECT_DOUBLE_EQ(tight({0, 2}, Coverage::kAll), 0.8);
  EXPECT_DOUBLE_EQ(tight({0}, Coverage::kAll, ConformalMethod::kRaps, {0.1, 1}), 0.8 + 0.1 * 2);
  EXPECT_DOUBLE_EQ(Nonconformity(ConformalMethod::kCp, f, {0}, Coverage::kAll, SetKind::kTight, 0.7), 0.8);
  // The sets are Eq. (12)'s: the crossing room is kept, and the first room always.
  for (const double q : {0.0, 0.4, 0.5, 0.75, 0.8, 1.0}) {
    EXPECT_EQ(PredictionSet(ConformalMethod::kAcp, f, q, SetKind::kTight, 0.3), AcpSet(f, q)) << q;
    EXPECT_EQ(PredictionSet(ConformalMethod::kAcp, f, q, SetKind::kConservative, 0.3), AcpSet(f, q)) << q;
  }
  EXPECT_EQ(PredictionSet(ConformalMethod::kAcp, f, 0.75, SetKind::kRandomized, 1.0), AcpSet(f, 0.75, true, 1.0));
  // A set holds a true room exactly when its tight score is at most q_hat.
  for (const double q : {0.0, 0.3, 0.5, 0.79, 0.8}) {
    for (const std::vector<int>& truth : {std::vector<int>{0}, {1}, {2}, {0, 2}}) {
      const auto set = PredictionSet(ConformalMethod::kAcp, f, q, SetKind::kTight, 0.0);
      EXPECT_EQ(Covers(set, truth, Coverage::kAny), tight(truth, Coverage::kAny) <= q);
      EXPECT_EQ(Covers(set, truth, Coverage::kAll), tight(truth, Coverage::kAll) <= q);
    }
  }
  EXPECT_EQ(ParseSetKind("tight"), SetKind::kTight);
  EXPECT_EQ(SetKindName(SetKind::kRandomized), "randomized");
  EXPECT_THROW(ParseSetKind("loose"), Error);
}

TEST(Conformal, QuantileRankAndTheInfiniteCase) {
  std::vector<double> s;
  for (int i = 10; i >= 1; --i) s.push_back(i);
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.1), 10);                        // ceil(11 * 0.9) = 10
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.2), 9);                         // ceil(11 * 0.8) = 9
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.5), 6);                         // ceil(5.5) = 6
  EXPECT_EQ(ConformalQuantile({1, 2, 3, 4, 5}, 0.1), kInfiniteQuantile);  // rank 6 > 5
  EXPECT_EQ(ConformalQuantile({}, 0.5), kInfiniteQuantile);
  EXPECT_EQ(MinimumCalibrationSize(0.1), 9);
  EXPECT_EQ(MinimumCalibrationSize(0.05), 19);
  std::vector<double> nine(9, 0.5);
  EXPECT_TRUE(std::isfinite(ConformalQuantile(nine, 0.1)));
  EXPECT_FALSE(std::isfinite(ConformalQuantile(std::vector<double>(8, 0.5), 0.1)));
  EXPECT_THROW(ConformalQuantile(s, 0), Error);
}

TEST(Conformal, EdgeCases) {
  // One room: every method returns it.
  EXPECT_EQ(AcpSet({1.0}, 0.1), std::vector<int>{0});
  EXPECT_EQ(Top1Set({1.0}), std::vector<int>{0});
  EXPECT_EQ(CpSet({1.0}, 0.0), std::vector<int>{0});
  // Equal scores: the order is the index order, every time.
  const std::vector<double> tie = {0.25, 0.25, 0.25, 0.25};
  EXPECT_EQ(RankOrder(tie), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(AcpSet(tie, 0.3), (std::vector<int>{0, 1}));
  // An infinite quantile gives the full set for ACP and CP.
  EXPECT_EQ(AcpSet(tie, kInfiniteQuantile).size(), 4u);
  EXPECT_EQ(CpSet(tie, kInfiniteQuantile).size(), 4u);
  EXPECT_TRUE(Covers({0, 2}, {2, 0}, Coverage::kAll));
  EXPECT_FALSE(Covers({0}, {2, 0}, Coverage::kAll));
  EXPECT_TRUE(Covers({0}, {2, 0}, Coverage::kAny));
  EXPECT_DOUBLE_EQ(SetIoU({0, 1, 2}, {1, 3}), 0.25);
}

// Exchangeable samples from a known model: logits ~ N(0, sigma), scores =
// softmax(logits), the true rooms drawn from the scores themselves (a
// calibrated classifier), one or two of them.
struct Sample {
  std::vector<double> scores;
  std::vector<int> truth;
};

std::vector<Sample> MakeSamples(int count, int rooms, int true_rooms, double sigma, bool uniform, uint64_t seed) {
  Rng rng(seed);
  std::vector<Sample> out;
  for (int s = 0; s < count; ++s) {
    Sample x;
    double total = 0;
    for (int r = 0; r < rooms; ++r) {
      x.scores.push_back(uniform ? 1.0 : std::exp(rng.Normal(0, sigma)));
      total += x.scores.back();
    }
    for (double& v : x.scores) v /= total;
    while (int(x.truth.size()) < true_rooms) {
      double u = rng.Uniform(), acc = 0;
      int pick = rooms - 1;
      for (int r = 0; r < rooms; ++r) {
        acc += x.scores[size_t(r)];
        if (u < acc) {
          pick = r;
          break;
        }
      }
      if (std::find(x.truth.begin(), x.truth.end(), pick) == x.truth.end()) x.truth.push_back(pick);
    }
    out.push_back(std::move(x));
  }
  return out;
}

struct SplitStats {
  double coverage = 0, set_size = 0;
};

// Mean coverage and set size over `splits` random calibration/test splits.
SplitStats Evaluate(const std::vector<Sample>& pool, ConformalMethod method, bool randomized, double alpha, int splits,
                    uint64_t seed) {
  Rng rng(seed);
  SplitStats stats;
  const size_t n_cal = pool.size() / 2;
  std::vector<size_t> order(pool.size());
  for (int split = 0; split < splits; ++split) {
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
    std::vector<double> cal;
    for (size_t k = 0; k < n_cal; ++k) {
      const Sample& s = pool[order[k]];
      cal.push_back(Nonconformity(method, s.scores, s.truth, Coverage::kAll, randomized, rng.Uniform()));
    }
    const double q_hat = ConformalQuantile(cal, alpha);
    double covered = 0, size = 0;
    for (size_t k = n_cal; k < pool.size(); ++k) {
      const Sample& s = pool[order[k]];
      const auto set = PredictionSet(method, s.scores, q_hat, randomized, rng.Uniform());
      covered += Covers(set, s.truth, Coverage::kAll);
      size += double(set.size());
    }
    stats.coverage += covered / double(pool.size() - n_cal);
    stats.set_size += size / double(pool.size() - n_cal);
  }
  stats.coverage /= splits;
  stats.set_size /= splits;
  return stats;
}

TEST(ConformalCoverage, HoldsOnExchangeableDataForEveryRoomCountAndAlpha) {
  const int kSplits = 200;
  for (const int rooms : {3, 8, 20}) {
    for (const int true_rooms : {1, 2}) {
      const std::vector<Sample> pool = MakeSamples(1000, rooms, true_rooms, 1.5, false, 100 + rooms * 7 + true_rooms);
      const double n_cal = 500;
      std::vector<double> acp_sizes;
      for (const double alpha : {0.05, 0.1, 0.3}) {
        const double lo = 1 - alpha - 0.01, hi = 1 - alpha + 1 / (n_cal + 1) + 0.01;
        const SplitStats cp = Evaluate(pool, ConformalMethod::kCp, false, alpha, kSplits, 1);
        const SplitStats racp = Evaluate(pool, ConformalMethod::kAcp, true, alpha, kSplits, 2);
        const SplitStats acp = Evaluate(pool, ConformalMethod::kAcp, false, alpha, kSplits, 3);
        EXPECT_GE(cp.coverage, lo) << rooms << " rooms, alpha " << alpha;
        EXPECT_LE(cp.coverage, hi) << rooms << " rooms, alpha " << alpha;
        EXPECT_GE(racp.coverage, lo) << rooms << " rooms, alpha " << alpha;
        EXPECT_LE(racp.coverage, hi) << rooms << " rooms, alpha " << alpha;
        // Eq. (12) keeps the room that crosses q_hat: conservative.
        EXPECT_GE(acp.coverage, lo) << rooms << " rooms, alpha " << alpha;
        std::printf(
            "rooms %2d, true %d, alpha %.2f: coverage CP %.3f, rACP %.3f, ACP %.3f (+%.3f over 1-alpha); "
            "set size CP %.2f, rACP %.2f, ACP %.2f\n",
            rooms, true_rooms, alpha, cp.coverage, racp.coverage, acp.coverage, acp.coverage - (1 - alpha), cp.set_size,
            racp.set_size, acp.set_size);
        acp_sizes.push_back(acp.set_size);
      }
      // Sets shrink as alpha grows.
      EXPECT_GE(acp_sizes[0], acp_sizes[1]);
      EXPECT_GE(acp_sizes[1], acp_sizes[2]);
    }
  }
}

TEST(ConformalCoverage, UniformScoresGiveOneMinusAlphaOfTheRooms) {
  for (const int rooms : {5, 20}) {
    const std::vector<Sample> pool = MakeSamples(1000, rooms, 1, 0, true, 900 + rooms);
    for (const double alpha : {0.1, 0.3}) {
      const SplitStats racp = Evaluate(pool, ConformalMethod::kAcp, true, alpha, 100, 4);
      EXPECT_NEAR(racp.set_size / rooms, 1 - alpha, 0.05) << rooms << " rooms, alpha " << alpha;
      EXPECT_NEAR(racp.coverage, 1 - alpha, 0.02);
    }
  }
}

TEST(Raps, KnownAnswers) {
  const std::vector<double> f = {0.2, 0.5, 0.3};  // pi = (1, 2, 0), cumulative 0.5, 0.8, 1.0
  EXPECT_EQ(ParseConformalMethod("raps"), ConformalMethod::kRaps);
  EXPECT_EQ(ConformalMethodName(ConformalMethod::kRaps), "raps");
  // lambda = 0.1, k_reg = 1: penalties 0, 0.1, 0.2 at ranks 1, 2, 3; penalised 0.5, 0.9, 1.2.
  const RapsParams p1{0.1, 1};
  EXPECT_NEAR(RapsNonconformity(f, {1}, Coverage::kAll, p1), 0.5, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {2}, Coverage::kAll, p1), 0.9, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {0}, Coverage::kAll, p1), 1.2, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {0, 2}, Coverage::kAll, p1), 1.2, 1e-12);  // the last true room
  EXPECT_NEAR(RapsNonconformity(f, {0, 2}, Coverage::kAny, p1), 0.9, 1e-12);  // the first true room
  EXPECT_NEAR(RapsNonconformity(f, {2}, Coverage::kAll, p1, true, 0.5), 0.5 + 0.5 * 0.3 + 0.1, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {1}, Coverage::kAll, p1, true, 0.5), 0.5 * 0.5, 1e-12);  // rank 1: no penalty
  EXPECT_EQ(RapsSet(f, 0.4, p1), (std::vector<int>{1}));
  EXPECT_EQ(RapsSet(f, 0.85, p1), (std::vector<int>{1, 2}));  // 0.9 > 0.85 is the crossing room
  EXPECT_EQ(AcpSet(f, 0.85), (std::vector<int>{1, 2, 0}));    // where ACP (0.8 <= 0.85) takes all three
  EXPECT_EQ(RapsSet(f, 0.95, p1), (std::vector<int>{1, 2, 0}));
  EXPECT_EQ(RapsSet(f, kInfiniteQuantile, p1).size(), 3u);
  // Randomised, u = 0.5: 0.25, 0.5 + 0.15 + 0.1 = 0.75, 0.8 + 0.1 + 0.2 = 1.1.
  EXPECT_EQ(RapsSet(f, 0.76, p1, true, 0.5), (std::vector<int>{1, 2}));
  EXPECT_EQ(RapsSet(f, 0.74, p1, true, 0.5), (std::vector<int>{1}));
  EXPECT_TRUE(RapsSet(f, 0.2, p1, true, 0.5).empty());
  // k_reg = 0 penalises the top room too: 0.6, 1.0, 1.3.
  const RapsParams p0{0.1, 0};
  EXPECT_NEAR(RapsNonconformity(f, {1}, Coverage::kAll, p0), 0.6, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {0}, Coverage::kAll, p0), 1.3, 1e-12);
  EXPECT_EQ(RapsSet(f, 0.55, p0), (std::vector<int>{1}));
  EXPECT_EQ(RapsSet(f, 0.95, p0), (std::vector<int>{1, 2}));
  // A large lambda with k_reg = 2: ranks 1 and 2 free, rank 3 costs 1.
  const RapsParams p2{1.0, 2};
  EXPECT_NEAR(RapsNonconformity(f, {2}, Coverage::kAll, p2), 0.8, 1e-12);
  EXPECT_NEAR(RapsNonconformity(f, {0}, Coverage::kAll, p2), 2.0, 1e-12);
  EXPECT_EQ(RapsSet(f, 0.7, p2), (std::vector<int>{1, 2}));
  EXPECT_EQ(RapsSet(f, 1.5, p2), (std::vector<int>{1, 2, 0}));          // capped at n
  EXPECT_EQ(RapsSet(f, 1.5, p2, true, 0.5), (std::vector<int>{1, 2}));  // 0.8 + 0.1 + 1 > 1.5
  // The dispatchers pass the parameters through.
  EXPECT_EQ(PredictionSet(ConformalMethod::kRaps, f, 0.85, false, 1.0, p1), RapsSet(f, 0.85, p1));
  EXPECT_DOUBLE_EQ(Nonconformity(ConformalMethod::kRaps, f, {0}, Coverage::kAll, false, 1.0, p1), 1.2);
  EXPECT_THROW(RapsNonconformity(f, {}, Coverage::kAll, p1), Error);
  EXPECT_THROW(RapsNonconformity(f, {3}, Coverage::kAll, p1), Error);
  EXPECT_THROW(RapsNonconformity(f, {0}, Coverage::kAll, RapsParams{-0.1, 0}), Error);
  EXPECT_THROW(RapsSet(f, 0.5, RapsParams{0.1, -1}), Error);
  EXPECT_THROW(Nonconformity(ConformalMethod::kTop1, f, {0}, Coverage::kAll), Error);
}

TEST(Raps, LambdaZeroOrARegularisationPastTheLastRankIsAcp) {
  const std::vector<Sample> pool = MakeSamples(200, 8, 2, 1.5, false, 77);
  Rng rng(5);
  for (const Sample& s : pool) {
    for (const RapsParams& p : {RapsParams{0, 0}, RapsParams{0, 3}, RapsParams{0.5, 8}}) {
      for (const Coverage c : {Coverage::kAll, Coverage::kAny}) {
        const double u = rng.Uniform();
        EXPECT_EQ(RapsNonconformity(s.scores, s.truth, c, p), AcpNonconformity(s.scores, s.truth, c));
        EXPECT_EQ(RapsNonconformity(s.scores, s.truth, c, p, true, u), AcpNonconformity(s.scores, s.truth, c, true, u));
      }
      for (const double q : {0.0, 0.3, 0.6, 0.9, 0.99, kInfiniteQuantile}) {
        const double u = rng.Uniform();
        EXPECT_EQ(RapsSet(s.scores, q, p), AcpSet(s.scores, q));
        EXPECT_EQ(RapsSet(s.scores, q, p, true, u), AcpSet(s.scores, q, true, u));
      }
    }
  }
}

// As Evaluate, for any coverage and RAPS parameters.
SplitStats EvaluateCoverage(const std::vector<Sample>& pool, ConformalMethod method, Coverage coverage, SetKind kind,
                            double alpha, int splits, uint64_t seed, const RapsParams& raps = {}) {
  Rng rng(seed);
  SplitStats stats;
  const size_t n_cal = pool.size() / 2;
  std::vector<size_t> order(pool.size());
  for (int split = 0; split < splits; ++split) {
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
    std::vector<double> cal;
    for (size_t k = 0; k < n_cal; ++k) {
      const Sample& s = pool[order[k]];
      cal.push_back(Nonconformity(method, s.scores, s.truth, coverage, kind, rng.Uniform(), raps));
    }
    const double q_hat = ConformalQuantile(cal, alpha);
    double covered = 0, size = 0;
    for (size_t k = n_cal; k < pool.size(); ++k) {
      const Sample& s = pool[order[k]];
      const auto set = PredictionSet(method, s.scores, q_hat, kind, rng.Uniform(), raps);
      if (kind != SetKind::kRandomized) {
        EXPECT_FALSE(set.empty());
      }
      covered += Covers(set, s.truth, coverage);
      size += double(set.size());
    }
    stats.coverage += covered / double(pool.size() - n_cal);
    stats.set_size += size / double(pool.size() - n_cal);
  }
  stats.coverage /= splits;
  stats.set_size /= splits;
  return stats;
}

// The same pools, splits and bands as HoldsOnExchangeableDataForEveryRoomCountAndAlpha.
void ExpectCoverage(ConformalMethod method, const std::vector<Coverage>& coverages, const RapsParams& raps) {
  const int kSplits = 200;
  for (const int rooms : {3, 8, 20}) {
    for (const int true_rooms : {1, 2}) {
      const std::vector<Sample> pool = MakeSamples(1000, rooms, true_rooms, 1.5, false, 100 + rooms * 7 + true_rooms);
      const double n_cal = 500;
      for (const Coverage coverage : coverages) {
        for (const double alpha : {0.05, 0.1, 0.3}) {
          const double lo = 1 - alpha - 0.01, hi = 1 - alpha + 1 / (n_cal + 1) + 0.01;
          const SplitStats randomized =
              EvaluateCoverage(pool, method, coverage, SetKind::kRandomized, alpha, kSplits, 2, raps);
          const SplitStats plain =
              EvaluateCoverage(pool, method, coverage, SetKind::kConservative, alpha, kSplits, 3, raps);
          // The same splits as `plain`: the tight sets are the conservative rule at a q_hat that is never larger.
          const SplitStats tight = EvaluateCoverage(pool, method, coverage, SetKind::kTight, alpha, kSplits, 3, raps);
          char what[96];
          std::snprintf(what, sizeof what, "%s, %d rooms, %d true, %s, alpha %.2f", ConformalMethodName(method).c_str(),
                        rooms, true_rooms, CoverageName(coverage).c_str(), alpha);
          EXPECT_GE(randomized.coverage, lo) << what;
          EXPECT_LE(randomized.coverage, hi) << what;
          EXPECT_GE(plain.coverage, lo) << what;  // conservative: the crossing room is kept
          // Tight: valid for its own score; ties at 0 (a true room ranked first) can lift it above 1 - alpha.
          EXPECT_GE(tight.coverage, lo) << what;
          EXPECT_LE(tight.coverage, plain.coverage + 1e-12) << what;
          EXPECT_LE(tight.set_size, plain.set_size + 1e-12) << what;
          std::printf("%s: coverage randomised %.3f, plain %.3f, tight %.3f; set size %.2f, %.2f, %.2f\n", what,
                      randomized.coverage, plain.coverage, tight.coverage, randomized.set_size, plain.set_size,
                      tight.set_size);
        }
      }
    }
  }
}

TEST(RapsCoverage, HoldsForAllAndAnyOnExchangeableData) {
  ExpectCoverage(ConformalMethod::kRaps, {Coverage::kAll, Coverage::kAny}, {0.05, 2});
}

// The test above checks ACP for kAll only.
TEST(ConformalCoverage, AcpAnyCoverageHoldsOnExchangeableData) {
  ExpectCoverage(ConformalMethod::kAcp, {Coverage::kAny}, {});
}

// Scores of random sharpness (logits ~ N(0, sigma), sigma in [0.2, 2.5]) and a
// true room whose rank does not depend on them: rank 1 with probability 1/2,
// 2 with 1/4 and so on. ACP sets follow the cumulative score and grow on the
// flat samples; RAPS with a large lambda cuts at nearly a fixed rank, which is
// what this rank distribution (concave in k) rewards.
TEST(Raps, ALargePenaltyGivesSmallerSetsThanAcpOnNoisyScores) {
  Rng rng(2021);
  const int rooms = 20;
  std::vector<Sample> pool;
  for (int i = 0; i < 2000; ++i) {
    Sample x;
    const double sigma = rng.Uniform(0.2, 2.5);
    double total = 0;
    for (int r = 0; r < rooms; ++r) {
      x.scores.push_back(std::exp(rng.Normal(0, sigma)));
      total += x.scores.back();
    }
    for (double& v : x.scores) v /= total;
    size_t rank = 0;
    while (rank + 1 < size_t(rooms) && rng.Bernoulli(0.5)) ++rank;
    x.truth = {RankOrder(x.scores)[rank]};
    pool.push_back(std::move(x));
  }
  const RapsParams raps{1.0, 1};
  for (const double alpha : {0.1, 0.2}) {
    const SplitStats acp =
        EvaluateCoverage(pool, ConformalMethod::kAcp, Coverage::kAll, SetKind::kConservative, alpha, 50, 8);
    const SplitStats rp =
        EvaluateCoverage(pool, ConformalMethod::kRaps, Coverage::kAll, SetKind::kConservative, alpha, 50, 8, raps);
    std::printf("alpha %.2f: set size ACP %.2f, RAPS %.2f; coverage ACP %.3f, RAPS %.3f\n", alpha, acp.set_size,
                rp.set_size, acp.coverage, rp.coverage);
    EXPECT_LT(rp.set_size, 0.8 * acp.set_size) << alpha;
    EXPECT_GE(rp.coverage, 1 - alpha - 0.01) << alpha;
  }
}

TEST(ConfidentQuantile, WithoutAMarginItIsEquationEight) {
  Rng rng(77);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = rng.Int(0, 60);
    std::vector<double> scores;
    std::vector<int> instruction, building;
    for (int i = 0; i < n; ++i) {
      scores.push_back(double(rng.Int(0, 12)) / 12);  // ties on purpose
      instruction.push_back(rng.Int(0, 5));
      building.push_back(rng.Int(0, 3));
    }
    std::sort(scores.begin(), scores.end());
    const std::vector<double> bounds = CoverageLowerBounds(scores, instruction, building, 0);
    EXPECT_TRUE(std::is_sorted(bounds.begin(), bounds.end()));
    for (const double alpha : {0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 0.9}) {
      EXPECT_EQ(ConfidentQuantile(scores, bounds, alpha), ConformalQuantile(scores, alpha)) << n << " " << alpha;
    }
  }
  EXPECT_NEAR(NormalQuantile(0.9), 1.2815516, 1e-6);
  EXPECT_NEAR(NormalQuantile(0.975), 1.9599640, 1e-6);
  EXPECT_NEAR(NormalQuantile(0.5), 0, 1e-12);
  EXPECT_THROW(NormalQuantile(1.0), Error);
  EXPECT_THROW(CoverageLowerBounds({0.1, 0.2}, {0}, {0, 0}, 1), Error);
  EXPECT_THROW(CoverageLowerBounds({0.2, 0.1}, {0, 0}, {0, 0}, 1), Error);
  EXPECT_THROW(CoverageLowerBounds({0.1, 0.2}, {0, 0}, {0, 0}, -1), Error);
}

// Scores of pairs that share instructions and buildings: s = a_instruction +
// b_building + e_pair, all normal, so the coverage of a threshold q on new
// instructions and buildings is exactly Phi(q / sigma).
struct ClusteredDraw {
  std::vector<double> scores;
  std::vector<int> instruction, building;
};
ClusteredDraw DrawClustered(Rng& rng, int instructions, int buildings, double sa, double sb, double se) {
  std::vector<double> a(static_cast<size_t>(instructions)), b(static_cast<size_t>(buildings));
  for (double& v : a) v = rng.Normal(0, sa);
  for (double& v : b) v = rng.Normal(0, sb);
  std::vector<std::pair<double, std::pair<int, int>>> pairs;
  for (int i = 0; i < instructions; ++i) {
    for (int j = 0; j < buildings; ++j) pairs.push_back({a[size_t(i)] + b[size_t(j)] + rng.Normal(0, se), {i, j}});
  }
  std::sort(pairs.begin(), pairs.end());
  ClusteredDraw d;
  for (const auto& [s, g] : pairs) {
    d.scores.push_back(s);
    d.instruction.push_back(g.first);
    d.building.push_back(g.second);
  }
  return d;
}

TEST(ConfidentQuantile, HoldsForNewInstructionsAndBuildingsWhereThePlainQuantileFallsShort) {
  // 40 instructions in 20 buildings, 800 pairs: most of the spread is the
  // instructions', as when a phrasing is misread in every building.
  const double alpha = 0.1, sa = 1.0, sb = 0.5, se = 0.7;
  const double sigma = std::sqrt(sa * sa + sb * sb + se * se);
  const auto coverage = [&](double q) { return 0.5 * std::erfc(-q / sigma / std::sqrt(2.0)); };
  Rng rng(2026);
  const int kDraws = 200;
  int plain_short = 0, confident_short = 0;
  double plain_mean = 0, confident_mean = 0;
  for (int draw = 0; draw < kDraws; ++draw) {
    const ClusteredDraw d = DrawClustered(rng, 40, 20, sa, sb, se);
    const double plain = coverage(ConformalQuantile(d.scores, alpha));
    const double confident = coverage(ConfidentQuantile(
        d.scores, CoverageLowerBounds(d.scores, d.instruction, d.building, NormalQuantile(0.9)), alpha));
    plain_short += plain < 1 - alpha;
    confident_short += confident < 1 - alpha;
    plain_mean += plain / kDraws;
    confident_mean += confident / kDraws;
  }
  std::printf("short of 90 %%: plain %d, at 90 %% confidence %d of %d draws; mean coverage %.3f, %.3f\n", plain_short,
              confident_short, kDraws, plain_mean, confident_mean);
  // The plain quantile holds on average but falls short in about half the
  // calibrations; the margin leaves about one in ten (the normal
  // approximation of 40 clusters, hence the slack).
  EXPECT_NEAR(plain_mean, 1 - alpha, 0.02);
  EXPECT_GT(plain_short, kDraws * 3 / 10);
  EXPECT_LE(confident_short, kDraws * 2 / 10);
  EXPECT_LT(confident_mean, 1 - alpha / 4);  // a margin, not the full set
}

TEST(ConfidentQuantile, OnIndependentPairsTheMarginIsTheBinomialOne) {
  // One pair per instruction and building: the clustered error is the
  // independent one, sqrt(p (1 - p) / (n - 1)) with the small-sample factor.
  const int n = 1000;
  std::vector<double> scores(n);
  std::vector<int> ids(n);
  for (int i = 0; i < n; ++i) {
    scores[size_t(i)] = double(i) / n;
    ids[size_t(i)] = i;
  }
  const std::vector<double> bounds = CoverageLowerBounds(scores, ids, ids, 1.0);
  const double p = 0.9;
  EXPECT_NEAR(bounds[size_t(p * n) - 1], p * n / (n + 1) - std::sqrt(p * (1 - p) / (n - 1)), 1e-9);
  // Ids are labels, not sizes: far-apart ids give the same bounds as 0..n-1.
  std::vector<int> far(n);
  for (int i = 0; i < n; ++i) far[size_t(i)] = 2000000000 - 1000 * i;
  EXPECT_EQ(CoverageLowerBounds(scores, far, far, 1.0), bounds);
  // A single instruction: no bound is finite, whatever the number of pairs.
  const std::vector<double> one = CoverageLowerBounds(scores, std::vector<int>(n, 0), ids, 1.0);
  EXPECT_EQ(ConfidentQuantile(scores, one, 0.5), kInfiniteQuantile);
  EXPECT_EQ(ConfidentQuantile(scores, CoverageLowerBounds(scores, std::vector<int>(n, 0), ids, 0), 0.5),
            ConformalQuantile(scores, 0.5));
}

}  // namespace
}  // namespace openplace
