#pragma once
// 2D polygons in metres (x, y in the world frame, z up). A Polygon2 is a
// simple polygon given by its vertices without repeating the first one.
#include <Eigen/Core>
#include <array>
#include <vector>

namespace openplace {

using Vec2 = Eigen::Vector2d;
using Polygon2 = std::vector<Vec2>;

struct Box2 {
  Vec2 min{0, 0};
  Vec2 max{0, 0};
  double Width() const { return max.x() - min.x(); }
  double Height() const { return max.y() - min.y(); }
  bool Contains(const Vec2& p) const {
    return p.x() >= min.x() && p.x() <= max.x() && p.y() >= min.y() && p.y() <= max.y();
  }
};

// A rectangle rotated by `yaw` (radians, counter-clockwise from +x) about its
// centre; half_size is (half length along its x, half width along its y).
struct OrientedRect {
  Vec2 center{0, 0};
  Vec2 half_size{0, 0};
  double yaw = 0;
  std::array<Vec2, 4> Corners() const;  // counter-clockwise
};

// Shoelace formula; positive when counter-clockwise.
double SignedArea(const Polygon2& polygon);
double Area(const Polygon2& polygon);
Vec2 Centroid(const Polygon2& polygon);
Box2 Bounds(const Polygon2& polygon);
// Reverses the vertex order when the polygon is clockwise.
void MakeCounterClockwise(Polygon2& polygon);
// Drops repeated vertices and vertices on a straight line between neighbours.
Polygon2 Simplified(const Polygon2& polygon, double tolerance = 1e-9);

// Crossing-number test; points on the boundary may go either way.
bool PointInPolygon(const Polygon2& polygon, const Vec2& p);
// Distance from p to the polygon's boundary.
double DistanceToBoundary(const Polygon2& polygon, const Vec2& p);
double DistanceToSegment(const Vec2& a, const Vec2& b, const Vec2& p);

// True when the closed segments ab and cd cross at a point interior to both
// (touching at endpoints or collinear overlap is not a proper crossing).
bool SegmentsCrossProperly(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);
// No two non-adjacent edges intersect and no two adjacent edges overlap.
bool IsSimple(const Polygon2& polygon);

// The rectangle lies inside the polygon (boundary contact allowed up to
// numerical tolerance).
bool RectInsidePolygon(const OrientedRect& rect, const Polygon2& polygon);
// Separating-axis test; rectangles that only touch do not overlap.
bool RectsOverlap(const OrientedRect& a, const OrientedRect& b);
OrientedRect Grown(const OrientedRect& rect, double margin);

// Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped.
Polygon2 ConvexHull(std::vector<Vec2> points);

// Single-linkage groups of `points`: points within `max_gap` of each other
// share a group. Groups come in the order of their first point, each with
// its points in the order a breadth-first walk from that point finds them.
// Quadratic in the number of points: meant for the cell edges of one
// boundary (hundreds).
std::vector<std::vector<size_t>> ChainedGroups(const std::vector<Vec2>& points, double max_gap);
// Minimum-area rectangle enclosing the points (rotating calipers over the
// hull's edges). half_size.x() >= half_size.y(): x is the long side.
OrientedRect MinAreaRect(const std::vector<Vec2>& points);

// Axis-aligned rectangle polygon, counter-clockwise.
Polygon2 RectPolygon(double x0, double y0, double x1, double y1);

// The part of `polygon` on the side of the line through `point` that
// `inward` points to (Sutherland-Hodgman against one half-plane), orientation
// kept; empty when nothing is left. A polygon that the line cuts into several
// pieces comes back joined along the line (zero-width bridges): use it where
// every line parallel to the cut meets the polygon in one interval.
Polygon2 ClipToHalfPlane(const Polygon2& polygon, const Vec2& point, const Vec2& inward);

}  // namespace openplace
