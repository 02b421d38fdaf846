#pragma once
// A 2D raster over a floor in the world frame. Cell (x, y) covers
// [origin_x + x * cell_m, origin_x + (x + 1) * cell_m) in x, likewise in y;
// row 0 is the lowest y. Images written from a grid are flipped so that
// their first row is the highest y, as map images are.
#include <cmath>
#include <cstdint>
#include <vector>

#include "openplace/geometry/polygon.h"

namespace openplace {

struct GridSpec {
  double origin_x = 0, origin_y = 0;  // world position of the corner of cell (0, 0)
  double cell_m = 0.05;
  int width = 0, height = 0;

  size_t size() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  int CellX(double wx) const { return static_cast<int>(std::floor((wx - origin_x) / cell_m)); }
  int CellY(double wy) const { return static_cast<int>(std::floor((wy - origin_y) / cell_m)); }
  Vec2 CellCenter(int x, int y) const { return {origin_x + (x + 0.5) * cell_m, origin_y + (y + 0.5) * cell_m}; }
  double CellArea() const { return cell_m * cell_m; }

  // A grid of `cell` metres over `box` with a border of at least one empty
  // cell on every side, so that a fill from the border goes round any shape
  // drawn inside.
  static GridSpec Around(const Box2& box, double cell) {
    GridSpec spec;
    spec.cell_m = cell;
    spec.origin_x = box.min.x() - cell;
    spec.origin_y = box.min.y() - cell;
    spec.width = static_cast<int>(std::ceil(box.Width() / cell)) + 3;
    spec.height = static_cast<int>(std::ceil(box.Height() / cell)) + 3;
    return spec;
  }
};

template <typename T>
struct Grid {
  GridSpec spec;
  std::vector<T> data;

  Grid() = default;
  explicit Grid(const GridSpec& s, T fill = T{}) : spec(s), data(s.size(), fill) {}
  T& at(int x, int y) { return data[static_cast<size_t>(y) * spec.width + x]; }
  const T& at(int x, int y) const { return data[static_cast<size_t>(y) * spec.width + x]; }
  int width() const { return spec.width; }
  int height() const { return spec.height; }
  size_t size() const { return data.size(); }
};

using LabelGrid = Grid<int32_t>;  // 0 = no room, i > 0 = room i

}  // namespace openplace
