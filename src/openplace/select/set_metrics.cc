#include "openplace/select/set_metrics.h"

#include <algorithm>
#include <cmath>

#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

SetEvaluation EvaluateSets(const SampleSet& set, size_t instructions, ConformalMethod method, double q_hat,
                           const RapsParams& raps, Coverage coverage, SetKind sets, uint64_t seed) {
  SetEvaluation e;
  e.per_instruction.assign(instructions, {});
  e.samples.assign(instructions, 0);
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const SelectionSample& s = set.samples[i];
    Require(s.instruction >= 0 && size_t(s.instruction) < instructions, "set metrics: sample instruction out of range");
    const auto chosen = PredictionSet(method, s.scores, q_hat, sets, UniformFromSeed(seed, i), raps);
    const bool covered = Covers(chosen, s.truth, coverage);
    SetStats& m = e.per_instruction[size_t(s.instruction)];
    m.rmiou += SetIoU(chosen, s.truth);
    m.coverage += covered ? 1 : 0;
    m.set_size += double(chosen.size());
    m.set_fraction += double(chosen.size()) / double(std::max<size_t>(1, s.scores.size()));
    ++e.samples[size_t(s.instruction)];
    e.mean.pooled_coverage += covered ? 1 : 0;
    e.mean.empty_share += chosen.empty() ? 1 : 0;
  }
  if (!set.samples.empty()) {
    e.mean.pooled_coverage /= double(set.samples.size());
    e.mean.empty_share /= double(set.samples.size());
  }
  int counted = 0;
  for (size_t q = 0; q < instructions; ++q) {
    if (e.samples[q] == 0) continue;
    SetStats& m = e.per_instruction[q];
    m.rmiou /= e.samples[q];
    m.coverage /= e.samples[q];
    m.set_size /= e.samples[q];
    m.set_fraction /= e.samples[q];
    e.mean.rmiou += m.rmiou;
    e.mean.coverage += m.coverage;
    e.mean.set_size += m.set_size;
    e.mean.set_fraction += m.set_fraction;
    ++counted;
  }
  if (counted > 0) {
    e.mean.rmiou /= counted;
    e.mean.coverage /= counted;
    e.mean.set_size /= counted;
    e.mean.set_fraction /= counted;
  }
  return e;
}

CoverageInterval PooledCoverageInterval(const SetEvaluation& e, double level, int resamples, uint64_t seed) {
  Require(level > 0 && level < 1 && resamples > 0, "set metrics: the interval needs a level in (0, 1) and draws");
  // Per instruction with samples: pairs and covered pairs.
  std::vector<std::pair<double, double>> counts;
  for (size_t q = 0; q < e.per_instruction.size(); ++q) {
    if (e.samples[q] == 0) continue;
    counts.emplace_back(double(e.samples[q]), e.per_instruction[q].coverage * double(e.samples[q]));
  }
  double pairs = 0, covered = 0;
  for (const auto& [n, c] : counts) {
    pairs += n;
    covered += c;
  }
  const double pooled = pairs > 0 ? covered / pairs : 0;
  if (counts.size() < 2) return {pooled, pooled};
  Rng rng(seed);
  std::vector<double> draws(static_cast<size_t>(resamples));
  for (double& d : draws) {
    double n = 0, c = 0;
    for (size_t k = 0; k < counts.size(); ++k) {
      const auto& [nk, ck] = counts[rng.Index(counts.size())];
      n += nk;
      c += ck;
    }
    d = c / n;
  }
  std::sort(draws.begin(), draws.end());
  const auto at = [&](double p) {
    return draws[std::min(draws.size() - 1, size_t(std::floor(p * double(draws.size() - 1) + 0.5)))];
  };
  return {at((1 - level) / 2), at(1 - (1 - level) / 2)};
}

}  // namespace openplace
