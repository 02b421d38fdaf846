#include "openplace/encode/walk_sum.h"

#include <algorithm>
#include <array>
#include <cstring>

#include "openplace/util/error.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define OPENPLACE_WALK_AVX2 1
#endif

namespace openplace {
namespace {

constexpr size_t kBlock = 2048;  // floats of q summed before they are gathered: 8 KB, in L1

// Inlined into the AVX2 function too, where it is vectorised for AVX2.
inline __attribute__((always_inline)) void SumBlockPortable(std::span<const float* const> parts,
                                                            std::span<const float> coefficients, size_t first,
                                                            size_t count, float* q) {
  float* out = q + first;
  const float c0 = coefficients[0];
  const float* p0 = parts[0] + first;
  for (size_t i = 0; i < count; ++i) out[i] = c0 * p0[i];
  for (size_t l = 1; l < parts.size(); ++l) {
    const float c = coefficients[l];
    const float* p = parts[l] + first;
    for (size_t i = 0; i < count; ++i) out[i] += c * p[i];
  }
}

size_t GatherPortable(const float* q, size_t first, size_t count, float bound, uint32_t* nodes, float* values,
                      size_t gathered) {
  // Without branches: the slot after the last gathered one takes the writes
  // of the values below the bound.
  for (size_t i = first; i < first + count; ++i) {
    nodes[gathered] = uint32_t(i);
    values[gathered] = q[i];
    gathered += q[i] >= bound ? 1 : 0;
  }
  return gathered;
}

#ifdef OPENPLACE_WALK_AVX2
// For each 8-bit mask of lanes, the permutation that moves those lanes to the
// front, in order (stream compaction with vpermps).
struct CompactTable {
  alignas(32) std::array<std::array<int32_t, 8>, 256> lanes{};
  CompactTable() {
    for (int mask = 0; mask < 256; ++mask) {
      int k = 0;
      for (int lane = 0; lane < 8; ++lane) {
        if (mask & (1 << lane)) lanes[size_t(mask)][size_t(k++)] = lane;
      }
    }
  }
};

__attribute__((target("avx2"))) size_t SumAndGatherAvx2(std::span<const float* const> parts,
                                                        std::span<const float> coefficients, size_t first, size_t count,
                                                        float bound, float* q, uint32_t* nodes, float* values,
                                                        size_t gathered) {
  static const CompactTable table;
  const __m256 bounds = _mm256_set1_ps(bound);
  const __m256i step = _mm256_set1_epi32(8);
  for (size_t start = first; start < first + count; start += kBlock) {
    const size_t n = std::min(kBlock, first + count - start);
    SumBlockPortable(parts, coefficients, start, n, q);  // vectorised for AVX2 in this function
    size_t i = start;
    __m256i index = _mm256_add_epi32(_mm256_set1_epi32(int32_t(start)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    for (; i + 8 <= start + n; i += 8) {
      const __m256 v = _mm256_loadu_ps(q + i);
      const int mask = _mm256_movemask_ps(_mm256_cmp_ps(v, bounds, _CMP_GE_OQ));
      const __m256i permutation = _mm256_load_si256(reinterpret_cast<const __m256i*>(table.lanes[size_t(mask)].data()));
      _mm256_storeu_ps(values + gathered, _mm256_permutevar8x32_ps(v, permutation));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(nodes + gathered),
                          _mm256_permutevar8x32_epi32(index, permutation));
      gathered += size_t(__builtin_popcount(unsigned(mask)));
      index = _mm256_add_epi32(index, step);
    }
    gathered = GatherPortable(q, i, start + n - i, bound, nodes, values, gathered);
  }
  return gathered;
}
#endif

}  // namespace

size_t SumAndGather(std::span<const float* const> parts, std::span<const float> coefficients, size_t first,
                    size_t count, float bound, float* q, uint32_t* nodes, float* values, size_t gathered,
                    bool allow_avx2) {
  Require(!parts.empty() && parts.size() == coefficients.size(), "walk sum: one coefficient per part, at least one");
#ifdef OPENPLACE_WALK_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && allow_avx2) {
    return SumAndGatherAvx2(parts, coefficients, first, count, bound, q, nodes, values, gathered);
  }
#endif
  for (size_t start = first; start < first + count; start += kBlock) {
    const size_t n = std::min(kBlock, first + count - start);
    SumBlockPortable(parts, coefficients, start, n, q);
    gathered = GatherPortable(q, start, n, bound, nodes, values, gathered);
  }
  return gathered;
}

float KthLargestNonNegative(std::span<const float> values, size_t k, std::vector<uint32_t>& scratch) {
  Require(k >= 1 && k <= values.size(), "walk select: k must be in [1, number of values]");
  // Level by level: the bits above `shift` are fixed to `prefix`, the next
  // `width` bits are counted (two interleaved histograms: one chains every
  // increment of a busy bucket through memory), and the bucket holding the
  // k-th largest fixes them. The values that share the prefix are carried
  // to the next level, compacted without branches.
  scratch.resize(2 * values.size() + 2);
  uint32_t* current = scratch.data();
  uint32_t* next = scratch.data() + values.size() + 1;
  size_t count = values.size();
  for (size_t i = 0; i < count; ++i) std::memcpy(&current[i], &values[i], sizeof(float));
  uint32_t prefix = 0;
  std::vector<uint32_t> partial;
  constexpr int kLevels[3][2] = {{21, 11}, {10, 11}, {0, 10}};  // (shift, width): small histograms to clear
  for (const auto& [shift, width] : kLevels) {
    const size_t buckets = size_t(1) << width;
    const uint32_t mask = uint32_t(buckets - 1);
    partial.assign(2 * buckets, 0);
    for (size_t i = 0; i < count; ++i) ++partial[(i & 1) * buckets + ((current[i] >> shift) & mask)];
    size_t bucket = buckets, above = 0;
    for (;;) {
      const size_t b = bucket - 1;
      const size_t in = size_t(partial[b]) + partial[buckets + b];
      if (above + in >= k) break;
      above += in;
      bucket = b;
    }
    --bucket;
    k -= above;
    prefix |= uint32_t(bucket) << shift;
    if (shift == 0) break;
    size_t kept = 0;
    for (size_t i = 0; i < count; ++i) {
      next[kept] = current[i];
      kept += ((current[i] >> shift) & mask) == bucket ? 1 : 0;
    }
    count = kept;
    std::swap(current, next);
  }
  float result;
  std::memcpy(&result, &prefix, sizeof result);
  return result;
}

void KeepLargest(std::span<const uint32_t> nodes, std::span<const float> values, size_t keep,
                 std::vector<uint32_t>& kept_nodes, std::vector<float>& kept_values, std::vector<uint32_t>& scratch) {
  Require(nodes.size() == values.size(), "walk select: one node per value");
  kept_nodes.clear();
  kept_values.clear();
  keep = std::min(keep, values.size());
  if (keep == 0) return;
  const float threshold = KthLargestNonNegative(values, keep, scratch);
  size_t above = 0;
  for (const float v : values) above += v > threshold ? 1 : 0;
  size_t ties = keep - above;  // equal to the threshold and kept
  kept_nodes.resize(values.size() + 1);
  kept_values.resize(values.size() + 1);
  size_t m = 0;
  for (size_t k = 0; k < values.size(); ++k) {
    const float v = values[k];
    // Bitwise, not logical: a short circuit compiles to the branch this avoids.
    const size_t tie = size_t(v == threshold) & size_t(ties > 0);
    ties -= tie;
    kept_nodes[m] = nodes[k];
    kept_values[m] = v;
    m += size_t(v > threshold) | tie;
  }
  kept_nodes.resize(m);
  kept_values.resize(m);
}

}  // namespace openplace
