#include "openplace/select/temperature.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

struct Labelled {
  std::vector<std::vector<double>> similarities;
  std::vector<std::vector<int>> truth;
};

// Similarities uniform in [-1, 1]; the answer drawn from softmax(t0 * s). With
// `two_right`, a second entry, uniform among the others, is also right: then
// P(truth set) is proportional to the sum of its softmax probabilities, which
// is the likelihood FitLogitScale maximises.
Labelled MakeLabelled(int count, int entries, double t0, bool two_right, uint64_t seed) {
  Rng rng(seed);
  Labelled out;
  for (int i = 0; i < count; ++i) {
    std::vector<double> s(static_cast<size_t>(entries)), p(static_cast<size_t>(entries));
    for (double& v : s) v = rng.Uniform(-1, 1);
    const double m = *std::max_element(s.begin(), s.end());
    double total = 0;
    for (size_t r = 0; r < s.size(); ++r) total += p[r] = std::exp(t0 * (s[r] - m));
    double u = rng.Uniform() * total, acc = 0;
    int answer = entries - 1;
    for (int r = 0; r < entries; ++r) {
      acc += p[size_t(r)];
      if (u < acc) {
        answer = r;
        break;
      }
    }
    std::vector<int> truth = {answer};
    if (two_right) {
      int other = rng.Int(0, entries - 2);
      if (other >= answer) ++other;
      truth.push_back(other);
      if (rng.Bernoulli(0.5)) std::swap(truth[0], truth[1]);
    }
    out.similarities.push_back(std::move(s));
    out.truth.push_back(std::move(truth));
  }
  return out;
}

TEST(Temperature, MeanNllKnownAnswers) {
  // softmax(1 * (0, log 3)) = (1/4, 3/4).
  const std::vector<std::vector<double>> s = {{0, std::log(3.0)}};
  EXPECT_NEAR(MeanNll(s, {{1}}, 1.0), -std::log(0.75), 1e-12);
  EXPECT_NEAR(MeanNll(s, {{0}}, 1.0), -std::log(0.25), 1e-12);
  EXPECT_NEAR(MeanNll(s, {{0, 1}}, 1.0), 0.0, 1e-12);              // one of them is certain
  EXPECT_NEAR(MeanNll(s, {{1, 1}}, 1.0), -std::log(0.75), 1e-12);  // a repeated index counts once
  // softmax(2 * (0, log 3)) = (1/10, 9/10); the mean over two samples.
  EXPECT_NEAR(MeanNll({s[0], s[0]}, {{0}, {1}}, 2.0), -(std::log(0.1) + std::log(0.9)) / 2, 1e-12);
  // Large scales do not overflow: -log softmax = 2000 exactly for the wrong entry.
  EXPECT_NEAR(MeanNll({{1, -1}}, {{1}}, 1000.0), 2000.0, 1e-9);
  EXPECT_NEAR(MeanNll({{1, -1}}, {{0}}, 1000.0), 0.0, 1e-12);
}

// The maximum-likelihood T has a relative standard error of about 3 % (T0 =
// 7.5) and 5 % (T0 = 30) at 2,000 samples (measured over 40 seeds), so a 5 %
// tolerance there would pass by luck of the seed; 20,000 samples bring it to
// 1 % and 1.7 %.
constexpr int kSamples = 20000;

TEST(Temperature, RecoversAKnownTemperature) {
  for (const double t0 : {7.5, 30.0}) {
    const Labelled data = MakeLabelled(kSamples, 10, t0, false, 11 + uint64_t(t0));
    const double t = FitLogitScale(data.similarities, data.truth);
    std::printf("T0 %.1f: fitted %.3f\n", t0, t);
    EXPECT_NEAR(t, t0, 0.05 * t0);
    const double at = MeanNll(data.similarities, data.truth, t);
    EXPECT_LE(at, MeanNll(data.similarities, data.truth, 0.8 * t));
    EXPECT_LE(at, MeanNll(data.similarities, data.truth, 1.25 * t));
    // The golden-section step is a true refinement: no worse than nearby values.
    EXPECT_LE(at, MeanNll(data.similarities, data.truth, t * (1 + 1e-3)));
    EXPECT_LE(at, MeanNll(data.similarities, data.truth, t * (1 - 1e-3)));
  }
}

TEST(Temperature, RecoversAKnownTemperatureWithTwoRightEntries) {
  const double t0 = 7.5;
  const Labelled data = MakeLabelled(kSamples, 10, t0, true, 23);
  const double t = FitLogitScale(data.similarities, data.truth);
  std::printf("T0 %.1f, two right entries: fitted %.3f\n", t0, t);
  EXPECT_NEAR(t, t0, 0.05 * t0);
  const double at = MeanNll(data.similarities, data.truth, t);
  EXPECT_LE(at, MeanNll(data.similarities, data.truth, 0.8 * t));
  EXPECT_LE(at, MeanNll(data.similarities, data.truth, 1.25 * t));
  // Counting only the first right entry is a different (and wrong) model.
  std::vector<std::vector<int>> first;
  for (const auto& truth : data.truth) first.push_back({truth[0]});
  const double t_first = FitLogitScale(data.similarities, first);
  std::printf("first right entry only: fitted %.3f\n", t_first);
  EXPECT_GT(std::abs(t_first - t0), 0.2 * t0);
}

TEST(Temperature, StaysInsideTheRange) {
  // Every answer is the top entry: the likelihood grows without bound in T.
  const std::vector<std::vector<double>> s = {{0.9, 0.1, -0.3}, {-0.5, 0.7, 0.2}};
  const double t = FitLogitScale(s, {{0}, {1}}, 0.5, 50);
  EXPECT_NEAR(t, 50, 50 * 1e-6);
  // Every answer is the bottom entry: the best is the smallest T.
  EXPECT_NEAR(FitLogitScale(s, {{2}, {0}}, 0.5, 50), 0.5, 0.5 * 1e-6);
  EXPECT_DOUBLE_EQ(FitLogitScale(s, {{0}, {1}}, 3, 3), 3);
}

TEST(Temperature, BadInputsThrow) {
  const std::vector<std::vector<double>> s = {{0.1, 0.2}, {0.3, 0.4}};
  EXPECT_THROW(FitLogitScale({}, {}), Error);
  EXPECT_THROW(MeanNll({}, {}, 1.0), Error);
  EXPECT_THROW(FitLogitScale(s, {{0}}), Error);       // sizes differ
  EXPECT_THROW(FitLogitScale(s, {{0}, {}}), Error);   // no right entry
  EXPECT_THROW(FitLogitScale(s, {{0}, {2}}), Error);  // outside the sample
  EXPECT_THROW(FitLogitScale(s, {{-1}, {1}}), Error);
  EXPECT_THROW(MeanNll(s, {{0}, {2}}, 1.0), Error);
  EXPECT_THROW(FitLogitScale({{}, {0.3}}, {{0}, {0}}), Error);  // an empty sample
  EXPECT_THROW(FitLogitScale({{NAN, 0.1}}, {{0}}), Error);
  EXPECT_THROW(FitLogitScale(s, {{0}, {1}}, 0, 10), Error);  // lo must be > 0
  EXPECT_THROW(FitLogitScale(s, {{0}, {1}}, 10, 1), Error);
}

}  // namespace
}  // namespace openplace
