#include "openplace/segment/components.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "openplace/segment/maps.h"

namespace openplace {
namespace {

// A grid from rows of characters, the first string being the highest row (as drawn).
Grid<uint8_t> FromRows(const std::vector<std::string>& rows) {
  GridSpec spec;
  spec.width = int(rows.front().size());
  spec.height = int(rows.size());
  Grid<uint8_t> g(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) g.at(x, y) = uint8_t(rows[size_t(spec.height - 1 - y)][size_t(x)] != '.');
  }
  return g;
}

TEST(Components, FourAndEightConnectivityDifferAtCornersAndNumberInRasterOrder) {
  const Grid<uint8_t> g = FromRows({"#..#", ".#.#", "...."});
  const auto in = [&](int x, int y) { return g.at(x, y) != 0; };
  int four = 0, eight = 0;
  const LabelGrid l4 = LabelComponents(g.spec, Connectivity::kFour, in, &four);
  const LabelGrid l8 = LabelComponents(g.spec, Connectivity::kEight, in, &eight);
  EXPECT_EQ(four, 3);   // the diagonal pair stays apart
  EXPECT_EQ(eight, 2);  // and joins at its corner
  // Row 0 is the lowest: the first cell in raster order is (1, 1), the middle '#'.
  EXPECT_EQ(l4.at(1, 1), 1);
  EXPECT_EQ(l4.at(3, 1), 2);
  EXPECT_EQ(l4.at(3, 2), 2);
  EXPECT_EQ(l4.at(0, 2), 3);
  EXPECT_EQ(l8.at(0, 2), l8.at(1, 1));
  EXPECT_EQ(l8.at(0, 0), 0);
}

TEST(Components, JoinedSplitsNeighboursWithDifferentKeys) {
  GridSpec spec;
  spec.width = 5;
  spec.height = 1;
  LabelGrid key(spec, 0);
  key.data = {7, 7, 3, 0, 7};
  int n = 0;
  const LabelGrid pieces = LabelComponents(
      spec, Connectivity::kFour, [&](int x, int y) { return key.at(x, y) != 0; },
      [&](int x, int y, int nx, int ny) { return key.at(x, y) == key.at(nx, ny); }, &n);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(pieces.data, (std::vector<int32_t>{1, 1, 2, 0, 3}));
}

TEST(Components, FillHolesFillsEnclosedBackgroundUpToTheLimitButNotWhatTouchesTheEdge) {
  const Grid<uint8_t> g = FromRows({"#######.", "#..#.#..", "#..###..", "#######."});
  const Grid<uint8_t> all = FillHoles(g);
  const Grid<uint8_t> small = FillHoles(g, 1);
  // The 4-cell hole and the 1-cell hole are filled; the background at the right edge is not.
  EXPECT_EQ(all.at(1, 1), 1);
  EXPECT_EQ(all.at(4, 2), 1);
  EXPECT_EQ(all.at(7, 1), 0);
  EXPECT_EQ(all.at(6, 2), 0);
  // With a limit of 1 cell only the small hole is filled.
  EXPECT_EQ(small.at(1, 1), 0);
  EXPECT_EQ(small.at(4, 2), 1);
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.data[i]) {
      EXPECT_EQ(all.data[i], 1);  // the mask itself stays
    }
  }
}

TEST(Components, NeighbourOffsetsListTheFourSidesFirst) {
  const auto four = NeighbourOffsets(Connectivity::kFour);
  const auto eight = NeighbourOffsets(Connectivity::kEight);
  ASSERT_EQ(four.size(), 4u);
  ASSERT_EQ(eight.size(), 8u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(std::abs(four[i][0]) + std::abs(four[i][1]), 1);
  for (size_t i = 4; i < 8; ++i) EXPECT_EQ(std::abs(eight[i][0]) + std::abs(eight[i][1]), 2);
}

}  // namespace
}  // namespace openplace
