#pragma once
// Walls of a floor derived from its room polygons: every polygon edge is cut
// at the vertices of the other rooms that lie on it, identical pieces are
// merged, and each piece remembers the rooms it bounds (one room: an
// exterior wall; two: an interior wall).
#include <vector>

#include "openplace/geometry/polygon.h"
#include "openplace/io/layout.h"

namespace openplace::synth {

struct WallPiece {
  Vec2 a{0, 0}, b{0, 0};
  std::vector<int> rooms;  // ids of the rooms on either side (1 or 2, sorted)
  double Length() const { return (b - a).norm(); }
  bool exterior() const { return rooms.size() == 1; }
};

// Pieces of all room edges on `floor`, within `tolerance_m` for collinearity.
std::vector<WallPiece> WallPieces(const BuildingLayout& layout, int floor, double tolerance_m = 0.01);

// Overlaps of the boundaries of two polygons: the collinear stretches their
// edges share, longest first.
struct Segment2 {
  Vec2 a{0, 0}, b{0, 0};
  double Length() const { return (b - a).norm(); }
};
std::vector<Segment2> SharedBoundary(const Polygon2& p, const Polygon2& q, double tolerance_m = 0.01);

}  // namespace openplace::synth
