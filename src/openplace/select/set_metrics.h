#pragma once
// How prediction sets do on samples with known right rooms: per instruction,
// RmIoU (Eq. 13), coverage and set size, then their means over instructions;
// what `openplace eval select` reports and sweeps over alpha.
#include <cstdint>
#include <vector>

#include "openplace/select/calibration.h"
#include "openplace/select/conformal.h"

namespace openplace {

struct SetStats {
  double rmiou = 0;            // mean over buildings of |C n C_true| / |C u C_true|
  double coverage = 0;         // share of buildings whose set covers (any / all)
  double set_size = 0;         // mean |C|
  double set_fraction = 0;     // mean |C| / rooms of the building
  double pooled_coverage = 0;  // over all pairs at once (only in SetEvaluation::mean): what the guarantee is about
  double empty_share = 0;      // share of all pairs whose set is empty (only in SetEvaluation::mean; randomised sets)
};

struct SetEvaluation {
  std::vector<SetStats> per_instruction;
  std::vector<int> samples;  // buildings with a right room, per instruction
  SetStats mean;             // means over the instructions with samples; pooled_coverage over all pairs
};

// The sets of `method` at `q_hat` (RAPS with `raps`) for every sample of
// `set`, of the kind `sets`; a randomised set draws u from (seed, sample index). `instructions`
// is the number of instructions the samples index.
// How far the pooled coverage could move with other instructions: the
// percentile interval (`level`, e.g. 0.95) of the pooled coverage over
// `resamples` bootstrap draws of the instructions with samples (with
// replacement, seeded). Pairs of one instruction fail or hold together (a
// misread instruction fails in every building), so the instructions, not the
// pairs, are the independent draws. {pooled, pooled} with fewer than two
// instructions with samples.
struct CoverageInterval {
  double lo = 0, hi = 0;
};
CoverageInterval PooledCoverageInterval(const SetEvaluation& e, double level = 0.95, int resamples = 2000,
                                        uint64_t seed = 1);

SetEvaluation EvaluateSets(const SampleSet& set, size_t instructions, ConformalMethod method, double q_hat,
                           const RapsParams& raps, Coverage coverage, SetKind sets, uint64_t seed);

}  // namespace openplace
