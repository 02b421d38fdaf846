#include "openplace/encode/walk_sum.h"

#include "openplace/util/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <vector>

namespace openplace {
namespace {

// Random walks with many equal values (as leaves of one hub have) and a
// reference computed element by element.
TEST(WalkSum, BothPathsGiveTheReferenceSumsAndGatherExactlyTheNodesAtTheBound) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(0.0f, 2.0f);
  for (const size_t n : {size_t(1), size_t(7), size_t(8), size_t(2047), size_t(2048), size_t(5003)}) {
    for (const size_t lemmas : {size_t(1), size_t(2), size_t(5)}) {
      std::vector<std::vector<float>> walks(lemmas, std::vector<float>(n));
      for (auto& walk : walks) {
        for (size_t i = 0; i < n; ++i) walk[i] = (i % 5 == 0) ? 0.5f : value(rng);
      }
      std::vector<const float*> parts;
      std::vector<float> coefficients;
      for (const auto& walk : walks) {
        parts.push_back(walk.data());
        coefficients.push_back(value(rng));
      }
      const float bound = 1.1f;
      std::vector<float> reference(n);
      std::vector<uint32_t> expected;
      for (size_t i = 0; i < n; ++i) {
        float s = coefficients[0] * walks[0][i];
        for (size_t l = 1; l < lemmas; ++l) s += coefficients[l] * walks[l][i];
        reference[i] = s;
        if (s >= bound) expected.push_back(uint32_t(i));
      }
      for (const bool avx2 : {false, true}) {
        SCOPED_TRACE(testing::Message() << "n " << n << ", lemmas " << lemmas << ", avx2 allowed " << avx2);
        std::vector<float> q(n, -1.0f), values(n + 8 + 3);
        std::vector<uint32_t> nodes(n + 8 + 3);
        // Three entries gathered before: appended after them.
        const size_t gathered =
            SumAndGather(parts, coefficients, 0, n, bound, q.data(), nodes.data(), values.data(), 3, avx2);
        EXPECT_EQ(std::memcmp(q.data(), reference.data(), n * sizeof(float)), 0) << "sums differ in their bits";
        ASSERT_EQ(gathered, 3 + expected.size());
        for (size_t k = 0; k < expected.size(); ++k) {
          EXPECT_EQ(nodes[3 + k], expected[k]);
          EXPECT_EQ(values[3 + k], reference[expected[k]]);
        }
        // A sub-range sums and gathers only there.
        if (n > 10) {
          std::vector<float> part_q(n, -1.0f);
          const size_t some =
              SumAndGather(parts, coefficients, 3, n - 6, bound, part_q.data(), nodes.data(), values.data(), 0, avx2);
          size_t want = 0;
          for (const uint32_t node : expected) want += (node >= 3 && node < n - 3) ? 1 : 0;
          EXPECT_EQ(some, want);
          EXPECT_EQ(part_q[2], -1.0f);
          EXPECT_EQ(part_q[n - 3], -1.0f);
          EXPECT_EQ(part_q[3], reference[3]);
        }
      }
    }
  }
}

TEST(WalkSum, KthLargestIsStdNthElementsOnTiesZerosAndSpreadOutValues) {
  std::mt19937 rng(11);
  std::vector<uint32_t> scratch;
  for (const size_t n : {size_t(1), size_t(2), size_t(9), size_t(1000), size_t(15000)}) {
    for (const int kind : {0, 1, 2}) {
      std::vector<float> values(n);
      for (size_t i = 0; i < n; ++i) {
        if (kind == 0) values[i] = std::uniform_real_distribution<float>(0.0f, 3.0f)(rng);
        if (kind == 1) values[i] = float(std::uniform_int_distribution<int>(0, 5)(rng)) * 0.25f;  // many ties, zeros
        if (kind == 2) values[i] = std::exp(std::normal_distribution<float>(0.0f, 8.0f)(rng));    // many exponents
      }
      for (const size_t k : {size_t(1), n / 3 + 1, n / 2 + 1, n}) {
        std::vector<float> sorted(values);
        std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(k - 1), sorted.end(), std::greater<float>());
        EXPECT_EQ(KthLargestNonNegative(values, k, scratch), sorted[k - 1])
            << "n " << n << " kind " << kind << " k " << k;
      }
    }
  }
  EXPECT_THROW(KthLargestNonNegative(std::vector<float>{1.0f}, 2, scratch), Error);
}

TEST(WalkSum, KeepLargestKeepsTheTopValuesAndTheFirstOfThoseTiedAtTheThreshold) {
  std::mt19937 rng(3);
  std::vector<uint32_t> scratch, kept_nodes;
  std::vector<float> kept_values;
  for (const size_t n : {size_t(0), size_t(1), size_t(10), size_t(3000)}) {
    std::vector<uint32_t> nodes(n);
    std::vector<float> values(n);
    for (size_t i = 0; i < n; ++i) {
      nodes[i] = uint32_t(3 * i + 1);
      values[i] = float(std::uniform_int_distribution<int>(0, 40)(rng)) / 8;  // many ties
    }
    for (const size_t keep : {size_t(0), size_t(1), n / 2, n, n + 5}) {
      // Reference: order by value (descending), then position; the first
      // `keep`, back in position order.
      std::vector<size_t> order(n);
      for (size_t i = 0; i < n; ++i) order[i] = i;
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] > values[b]; });
      order.resize(std::min(keep, n));
      std::sort(order.begin(), order.end());
      KeepLargest(nodes, values, keep, kept_nodes, kept_values, scratch);
      ASSERT_EQ(kept_nodes.size(), order.size()) << "n " << n << " keep " << keep;
      for (size_t k = 0; k < order.size(); ++k) {
        EXPECT_EQ(kept_nodes[k], nodes[order[k]]);
        EXPECT_EQ(kept_values[k], values[order[k]]);
      }
    }
  }
}

}  // namespace
}  // namespace openplace
