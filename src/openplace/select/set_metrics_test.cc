#include "openplace/select/set_metrics.h"

#include <gtest/gtest.h>

#include "openplace/util/error.h"

namespace openplace {
namespace {

SelectionSample Sample(int instruction, std::vector<double> scores, std::vector<int> truth) {
  SelectionSample s;
  s.instruction = instruction;
  s.scores = std::move(scores);
  s.truth = std::move(truth);
  return s;
}

// Two instructions over two buildings, and a third instruction without samples.
SampleSet Samples() {
  SampleSet set;
  set.samples = {Sample(0, {0.6, 0.3, 0.1}, {1}), Sample(0, {0.5, 0.5}, {0}), Sample(1, {0.2, 0.7, 0.1}, {2})};
  return set;
}

TEST(SetMetrics, TopOneByHand) {
  // Sets {0}, {0} (equal scores keep room order) and {1}: only the second is right.
  const SetEvaluation e =
      EvaluateSets(Samples(), 3, ConformalMethod::kTop1, 0, {}, Coverage::kAny, SetKind::kConservative, 1);
  ASSERT_EQ(e.per_instruction.size(), 3u);
  EXPECT_EQ(e.samples, (std::vector<int>{2, 1, 0}));
  EXPECT_DOUBLE_EQ(e.per_instruction[0].rmiou, 0.5);
  EXPECT_DOUBLE_EQ(e.per_instruction[0].coverage, 0.5);
  EXPECT_DOUBLE_EQ(e.per_instruction[0].set_size, 1);
  EXPECT_DOUBLE_EQ(e.per_instruction[0].set_fraction, (1.0 / 3 + 1.0 / 2) / 2);
  EXPECT_DOUBLE_EQ(e.per_instruction[1].rmiou, 0);
  // Means over the two instructions that have samples; pooled over the three pairs.
  EXPECT_DOUBLE_EQ(e.mean.rmiou, 0.25);
  EXPECT_DOUBLE_EQ(e.mean.coverage, 0.25);
  EXPECT_DOUBLE_EQ(e.mean.set_fraction, ((1.0 / 3 + 1.0 / 2) / 2 + 1.0 / 3) / 2);
  EXPECT_DOUBLE_EQ(e.mean.pooled_coverage, 1.0 / 3);
}

TEST(SetMetrics, ConformalSetsByHand) {
  // CP at q_hat 0.75 keeps the rooms with f >= 0.25: {0, 1}, {0, 1}, {1}.
  const SetEvaluation cp =
      EvaluateSets(Samples(), 3, ConformalMethod::kCp, 0.75, {}, Coverage::kAny, SetKind::kConservative, 1);
  EXPECT_DOUBLE_EQ(cp.per_instruction[0].rmiou, 0.5);
  EXPECT_DOUBLE_EQ(cp.per_instruction[0].coverage, 1);
  EXPECT_DOUBLE_EQ(cp.per_instruction[0].set_size, 2);
  EXPECT_DOUBLE_EQ(cp.per_instruction[1].set_size, 1);
  EXPECT_DOUBLE_EQ(cp.mean.pooled_coverage, 2.0 / 3);
  EXPECT_DOUBLE_EQ(cp.mean.empty_share, 0);
  // CP at q_hat 0.35 keeps f >= 0.65: {}, {}, {1}: two of three sets are empty.
  EXPECT_DOUBLE_EQ(EvaluateSets(Samples(), 3, ConformalMethod::kCp, 0.35, {}, Coverage::kAny, SetKind::kConservative, 1)
                       .mean.empty_share,
                   2.0 / 3);
  // ACP at q_hat 0.85: the prefix up to and including the first room whose
  // cumulative score passes it: {0, 1} (0.6, 0.9), {0, 1} (0.5, 1.0), {1, 0} (0.7, 0.9).
  const SetEvaluation acp =
      EvaluateSets(Samples(), 3, ConformalMethod::kAcp, 0.85, {}, Coverage::kAny, SetKind::kConservative, 1);
  EXPECT_DOUBLE_EQ(acp.per_instruction[0].set_size, 2);
  EXPECT_DOUBLE_EQ(acp.per_instruction[0].rmiou, 0.5);
  EXPECT_DOUBLE_EQ(acp.per_instruction[0].coverage, 1);
  EXPECT_DOUBLE_EQ(acp.per_instruction[1].set_size, 2);
  EXPECT_DOUBLE_EQ(acp.per_instruction[1].coverage, 0);
  // A larger threshold never covers less.
  const SetEvaluation wider =
      EvaluateSets(Samples(), 3, ConformalMethod::kAcp, 0.99, {}, Coverage::kAny, SetKind::kConservative, 1);
  EXPECT_GE(wider.mean.pooled_coverage, acp.mean.pooled_coverage);
  EXPECT_DOUBLE_EQ(wider.mean.pooled_coverage, 1);
  // Randomised sets are fixed by the seed.
  const SetEvaluation a =
      EvaluateSets(Samples(), 3, ConformalMethod::kAcp, 0.85, {}, Coverage::kAny, SetKind::kRandomized, 7);
  const SetEvaluation b =
      EvaluateSets(Samples(), 3, ConformalMethod::kAcp, 0.85, {}, Coverage::kAny, SetKind::kRandomized, 7);
  EXPECT_DOUBLE_EQ(a.mean.set_size, b.mean.set_size);
  EXPECT_THROW(EvaluateSets(Samples(), 1, ConformalMethod::kTop1, 0, {}, Coverage::kAny, SetKind::kConservative, 1),
               Error);
}

TEST(SetMetrics, ThePooledCoverageIntervalResamplesInstructions) {
  // Instruction q has q + 1 buildings; the even ones are always covered, the odd ones never.
  SetEvaluation e;
  const int instructions = 20;
  e.per_instruction.assign(instructions + 1, {});
  e.samples.assign(instructions + 1, 0);  // the last has no samples and is left out
  double pairs = 0, covered = 0;
  for (int q = 0; q < instructions; ++q) {
    e.samples[size_t(q)] = q + 1;
    e.per_instruction[size_t(q)].coverage = q % 2 == 0 ? 1.0 : 0.0;
    pairs += q + 1;
    covered += q % 2 == 0 ? q + 1 : 0;
  }
  const double pooled = covered / pairs;
  const CoverageInterval ci = PooledCoverageInterval(e);
  EXPECT_LT(ci.lo, pooled);
  EXPECT_GT(ci.hi, pooled);
  EXPECT_GE(ci.lo, 0.0);
  EXPECT_LE(ci.hi, 1.0);
  // Half the instructions fail outright: the interval is wide (about +-0.23 for 20 instructions).
  EXPECT_GT(ci.hi - ci.lo, 0.25);
  EXPECT_LT(ci.hi - ci.lo, 0.7);
  // The same seed, the same interval; a lower level, a narrower one.
  const CoverageInterval again = PooledCoverageInterval(e);
  EXPECT_EQ(again.lo, ci.lo);
  EXPECT_EQ(again.hi, ci.hi);
  const CoverageInterval half = PooledCoverageInterval(e, 0.5);
  EXPECT_GE(half.lo, ci.lo);
  EXPECT_LE(half.hi, ci.hi);
  // Every instruction covered alike: no spread at all.
  for (auto& m : e.per_instruction) m.coverage = 0.9;
  const CoverageInterval flat = PooledCoverageInterval(e);
  EXPECT_NEAR(flat.lo, 0.9, 1e-12);
  EXPECT_NEAR(flat.hi, 0.9, 1e-12);
  EXPECT_THROW(PooledCoverageInterval(e, 1.5), Error);
}

}  // namespace
}  // namespace openplace
