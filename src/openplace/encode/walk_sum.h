#pragma once
// The inner loops of a "pagerank" text in LexicalEncoder: the weighted sum of
// its lemmas' walks over every WordNet node (118k floats per lemma) and the
// gathering of the nodes whose sum reaches a bound. They run once per new
// text over vectors that do not fit in cache, so they are written for
// memory traffic (one read of each walk, blocks that stay in L1) and use
// AVX2 where the CPU has it, chosen at run time: the build targets SSE2.
// Both paths do the same float operations in the same order (a
// multiplication, then additions in lemma order; no fused multiply-add), so
// they give the same bits.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace openplace {

// For i in [first, first + count): q[i] = sum_l coefficients[l] * parts[l][i]
// (parts[0] first); then every i with q[i] >= bound is appended, in order, to
// nodes[gathered...] (its index) and values[gathered...] (q[i]). Returns the
// new number gathered. nodes and values need room for count + 8 entries
// past `gathered`. `allow_avx2` false forces the portable path (tests).
size_t SumAndGather(std::span<const float* const> parts, std::span<const float> coefficients, size_t first,
                    size_t count, float bound, float* q, uint32_t* nodes, float* values, size_t gathered,
                    bool allow_avx2 = true);

// The k-th largest of `values` (1 <= k <= values.size()), all non-negative
// and not NaN: equal to std::nth_element's, found without comparisons. The
// bits of a non-negative float order like the float, so three counting
// passes over 11, 11 and 10 of them narrow it down to one value. Partitioning
// mispredicts about every other branch on a walk's values, which cost five
// times as much here. `scratch` is reused between calls.
float KthLargestNonNegative(std::span<const float> values, size_t k, std::vector<uint32_t>& scratch);

// The `keep` largest values (all when there are fewer) with their nodes,
// in the given order: every value above the keep-th largest, and of those
// equal to it the first ones (the lowest nodes when `nodes` is increasing).
// Values must be non-negative and not NaN. Chosen without branches: about
// half of a walk's gathered values are above, in no order a branch
// predictor could follow.
void KeepLargest(std::span<const uint32_t> nodes, std::span<const float> values, size_t keep,
                 std::vector<uint32_t>& kept_nodes, std::vector<float>& kept_values, std::vector<uint32_t>& scratch);

}  // namespace openplace
