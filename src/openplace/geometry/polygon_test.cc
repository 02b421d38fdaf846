#include "openplace/geometry/polygon.h"

#include <gtest/gtest.h>

#include <cmath>

namespace openplace {
namespace {

Polygon2 LShape() {
  // 4 x 4 square missing its top-right 2 x 2 quarter: area 12.
  return {Vec2(0, 0), Vec2(4, 0), Vec2(4, 2), Vec2(2, 2), Vec2(2, 4), Vec2(0, 4)};
}

TEST(Polygon, AreaOrientationAndCentroidOfKnownShapes) {
  Polygon2 l = LShape();
  EXPECT_DOUBLE_EQ(SignedArea(l), 12.0);
  Polygon2 reversed(l.rbegin(), l.rend());
  EXPECT_DOUBLE_EQ(SignedArea(reversed), -12.0);
  MakeCounterClockwise(reversed);
  EXPECT_DOUBLE_EQ(SignedArea(reversed), 12.0);
  // Centroid of the L: (3 squares of 2x2 at (1,1),(3,1),(1,3)) -> (5/3, 5/3).
  const Vec2 c = Centroid(l);
  EXPECT_NEAR(c.x(), 5.0 / 3.0, 1e-12);
  EXPECT_NEAR(c.y(), 5.0 / 3.0, 1e-12);
}

TEST(Polygon, PointInPolygonRespectsTheNotch) {
  const Polygon2 l = LShape();
  EXPECT_TRUE(PointInPolygon(l, Vec2(1, 3)));
  EXPECT_TRUE(PointInPolygon(l, Vec2(3, 1)));
  EXPECT_FALSE(PointInPolygon(l, Vec2(3, 3)));
  EXPECT_FALSE(PointInPolygon(l, Vec2(-1, 1)));
  EXPECT_NEAR(DistanceToBoundary(l, Vec2(1, 1)), 1.0, 1e-12);
}

TEST(Polygon, SimplicityDetectsBowTieAndTouchingEdges) {
  EXPECT_TRUE(IsSimple(LShape()));
  const Polygon2 bow_tie = {Vec2(0, 0), Vec2(2, 2), Vec2(2, 0), Vec2(0, 2)};
  EXPECT_FALSE(IsSimple(bow_tie));
  const Polygon2 spike = {Vec2(0, 0), Vec2(2, 0), Vec2(1, 0), Vec2(1, 1)};
  EXPECT_FALSE(IsSimple(spike));
}

TEST(Polygon, RectInsidePolygonRejectsRectOverTheNotch) {
  const Polygon2 l = LShape();
  OrientedRect r{Vec2(1, 1), Vec2(0.9, 0.9), 0};
  EXPECT_TRUE(RectInsidePolygon(r, l));
  r.center = Vec2(2.5, 2.5);
  r.half_size = Vec2(0.4, 0.4);
  EXPECT_FALSE(RectInsidePolygon(r, l));
  // Spans the concave corner: corners all inside but the notch vertex (2,2) is inside it.
  r = OrientedRect{Vec2(2, 2), Vec2(0.5, 0.5), 0};
  EXPECT_FALSE(RectInsidePolygon(r, l));
  // Flush against the wall is inside.
  r = OrientedRect{Vec2(0.5, 1), Vec2(0.5, 0.5), 0};
  EXPECT_TRUE(RectInsidePolygon(r, l));
}

TEST(Polygon, RectsOverlapUsesSeparatingAxes) {
  const OrientedRect a{Vec2(0, 0), Vec2(1, 0.5), 0};
  OrientedRect b{Vec2(2.5, 0), Vec2(1, 0.5), 0};
  EXPECT_FALSE(RectsOverlap(a, b));
  b.center.x() = 1.9;
  EXPECT_TRUE(RectsOverlap(a, b));
  // Rotated 45 degrees near the corner: the AABBs overlap, the rectangles do not.
  OrientedRect c{Vec2(1.1, 0.6), Vec2(0.5, 0.05), -M_PI / 4};
  EXPECT_FALSE(RectsOverlap(a, c));
  EXPECT_TRUE(RectsOverlap(Grown(a, 0.5), c));
}

}  // namespace
}  // namespace openplace
