#include "openplace/segment/components.h"

namespace openplace {

std::span<const std::array<int, 2>> NeighbourOffsets(Connectivity connectivity) {
  static constexpr std::array<std::array<int, 2>, 8> kOffsets = {
      {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}}};
  return {kOffsets.data(), connectivity == Connectivity::kFour ? size_t(4) : size_t(8)};
}

}  // namespace openplace
