#include "openplace/select/set_metrics.h"

#include <algorithm>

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

}  // namespace openplace
