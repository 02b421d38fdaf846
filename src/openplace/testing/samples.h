#pragma once
// Test-only: selection samples drawn from a known model, for tests that need
// a calibration without maps.
#include <cmath>

#include "openplace/select/calibration.h"
#include "openplace/util/random.h"

namespace openplace::testing_util {

// `count` samples of `rooms` rooms over instructions 0..instructions-1 and
// buildings of `instructions` samples each: softmax scores of N(0, 1.5)
// logits, one true room drawn uniformly.
inline SampleSet KnownModelSamples(int count, int instructions, int rooms, uint64_t seed) {
  SampleSet set;
  set.skipped_per_instruction.assign(size_t(instructions), 0);
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    SelectionSample s;
    s.instruction = i % instructions;
    s.building = i / instructions;
    double total = 0;
    for (int r = 0; r < rooms; ++r) {
      s.scores.push_back(std::exp(rng.Normal(0, 1.5)));
      total += s.scores.back();
    }
    for (double& v : s.scores) v /= total;
    s.truth = {int(rng.Index(size_t(rooms)))};
    set.samples.push_back(s);
  }
  return set;
}

}  // namespace openplace::testing_util
