#pragma once
// Connected components on grids: the one flood fill behind wall pieces and
// clutter (region_detector), hole filling (maps), plan pieces (plans) and
// the evaluation's region counts; and the one breadth-first growth of labels
// behind rooms taking their walls (region_detector, plans) and regrowth.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "openplace/segment/grid.h"

namespace openplace {

enum class Connectivity { kFour, kEight };

// The offsets (dx, dy) of a cell's neighbours: right, left, up, down, then
// the four diagonals for kEight.
std::span<const std::array<int, 2>> NeighbourOffsets(Connectivity connectivity);

// Labels 1..n the connected components of the cells (x, y) of `spec` for
// which `in(x, y)` holds; neighbours join when `joined(x, y, nx, ny)` holds
// as well. Cells outside every component are 0. Components are numbered in
// the raster order (row 0 first) of their first cell. `count` (when given)
// receives n.
template <typename In, typename Joined>
LabelGrid LabelComponents(const GridSpec& spec, Connectivity connectivity, In in, Joined joined, int* count = nullptr) {
  LabelGrid labels(spec, 0);
  const auto offsets = NeighbourOffsets(connectivity);
  int next = 0;
  std::vector<int> stack;
  for (int y0 = 0; y0 < spec.height; ++y0) {
    for (int x0 = 0; x0 < spec.width; ++x0) {
      if (labels.at(x0, y0) != 0 || !in(x0, y0)) continue;
      labels.at(x0, y0) = ++next;
      stack.assign(1, y0 * spec.width + x0);
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        const int x = c % spec.width, y = c / spec.width;
        for (const auto& [dx, dy] : offsets) {
          const int nx = x + dx, ny = y + dy;
          if (!spec.Contains(nx, ny) || labels.at(nx, ny) != 0 || !in(nx, ny) || !joined(x, y, nx, ny)) continue;
          labels.at(nx, ny) = next;
          stack.push_back(ny * spec.width + nx);
        }
      }
    }
  }
  if (count != nullptr) *count = next;
  return labels;
}

// The components of the cells for which `in` holds, any two neighbours joined.
template <typename In>
LabelGrid LabelComponents(const GridSpec& spec, Connectivity connectivity, In in, int* count = nullptr) {
  return LabelComponents(
      spec, connectivity, in, [](int, int, int, int) { return true; }, count);
}

// Multi-source breadth-first growth: every cell with a non-zero label is a
// source, and labels spread through `offsets` into the cells whose label is
// 0 and where grow(cell index) holds, for at most `max_steps` steps (< 0: no
// limit). A cell takes the label of the first cell that reaches it, sources
// and each step's frontier taken in raster order and the offsets in their
// order, so the result is the same on every run.
template <typename Grow>
void GrowLabels(LabelGrid& labels, std::span<const std::array<int, 2>> offsets, int max_steps, Grow grow) {
  const GridSpec& spec = labels.spec;
  const size_t width = static_cast<size_t>(spec.width);
  std::vector<size_t> frontier, next;
  for (size_t c = 0; c < labels.size(); ++c) {
    if (labels.data[c] != 0) frontier.push_back(c);
  }
  for (int step = 0; (max_steps < 0 || step < max_steps) && !frontier.empty(); ++step) {
    next.clear();
    for (const size_t c : frontier) {
      const int x = static_cast<int>(c % width), y = static_cast<int>(c / width);
      for (const auto& [dx, dy] : offsets) {
        const int nx = x + dx, ny = y + dy;
        if (!spec.Contains(nx, ny)) continue;
        const size_t n = static_cast<size_t>(ny) * width + static_cast<size_t>(nx);
        if (labels.data[n] != 0 || !grow(n)) continue;
        labels.data[n] = labels.data[c];
        next.push_back(n);
      }
    }
    frontier.swap(next);
  }
}

}  // namespace openplace
