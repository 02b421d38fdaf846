#include "openplace/geometry/polygon.h"

#include <gtest/gtest.h>

#include <cmath>

namespace openplace {
namespace {

Polygon2 LShape() {
  // 4 x 4 square missing its top-right 2 x 2 quarter: area 12.
  return {Vec2(0, 0), Vec2(4, 0), Vec2(4, 2), Vec2(2, 2), Vec2(2, 4), Vec2(0, 4)};
}

TEST(Polygon, AreaAndCentroidHoldFarFromTheOrigin) {
  // A 4 x 3 m room at survey coordinates: the shoelace products there are
  // ~10^12 and would cancel the room's 12 m^2 away.
  const Vec2 far(651234.25, 5412345.5);
  Polygon2 room = {{0, 0}, {4, 0}, {4, 3}, {0, 3}};
  for (Vec2& v : room) v += far;
  EXPECT_NEAR(SignedArea(room), 12.0, 1e-6);
  EXPECT_NEAR((Centroid(room) - far - Vec2(2, 1.5)).norm(), 0.0, 1e-6);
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

TEST(Polygon, ClipToHalfPlaneKeepsTheKnownPartOfAnLShape) {
  // 4 x 3 with the 2 x 1 top-right corner notched out: area 10.
  const Polygon2 l = {{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 3}, {0, 3}};
  const Polygon2 left = ClipToHalfPlane(l, Vec2(3, 0), Vec2(-1, 0));  // x <= 3
  EXPECT_NEAR(SignedArea(left), 10.0 - 1.0 * 2.0, 1e-12);
  EXPECT_EQ(left.size(), 6u);
  const Polygon2 right = ClipToHalfPlane(l, Vec2(1, 0), Vec2(1, 0));  // x >= 1
  EXPECT_NEAR(SignedArea(right), 10.0 - 1.0 * 3.0, 1e-12);
  const Polygon2 top = ClipToHalfPlane(l, Vec2(0, 2.5), Vec2(0, 1));  // y >= 2.5: the stem only
  EXPECT_NEAR(Area(top), 2.0 * 0.5, 1e-12);
  EXPECT_EQ(top.size(), 4u);
  EXPECT_TRUE(ClipToHalfPlane(l, Vec2(5, 0), Vec2(1, 0)).empty());
  EXPECT_NEAR(Area(ClipToHalfPlane(l, Vec2(-1, 0), Vec2(1, 0))), 10.0, 1e-12);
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

TEST(Polygon, ConvexHullDropsInteriorAndCollinearPoints) {
  const std::vector<Vec2> points = {{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 1}, {0, 2}, {0.5, 1.5}, {1, 0}};
  const Polygon2 hull = ConvexHull(points);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_GT(SignedArea(hull), 0);  // counter-clockwise
  EXPECT_NEAR(Area(hull), 4.0, 1e-12);
}

TEST(Polygon, MinAreaRectRecoversARotatedRectangle) {
  // A 4 x 1.5 rectangle rotated by 30 degrees, plus points inside it.
  const double yaw = M_PI / 6;
  const Vec2 u(std::cos(yaw), std::sin(yaw)), v(-std::sin(yaw), std::cos(yaw)), c(3, -2);
  std::vector<Vec2> points;
  for (const double a : {-2.0, 2.0}) {
    for (const double b : {-0.75, 0.75}) points.push_back(c + a * u + b * v);
  }
  points.push_back(c + 0.3 * u);
  const OrientedRect r = MinAreaRect(points);
  EXPECT_NEAR(r.center.x(), 3, 1e-9);
  EXPECT_NEAR(r.center.y(), -2, 1e-9);
  EXPECT_NEAR(r.half_size.x(), 2, 1e-9);  // long side first
  EXPECT_NEAR(r.half_size.y(), 0.75, 1e-9);
  // The long axis is parallel to u (yaw defined modulo pi).
  EXPECT_NEAR(std::abs(std::cos(r.yaw) * u.x() + std::sin(r.yaw) * u.y()), 1, 1e-9);
  // An L-shaped room: the box is its bounding rectangle, not smaller.
  const Polygon2 l = {{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 3}, {0, 3}};
  const OrientedRect box = MinAreaRect(l);
  EXPECT_NEAR(4 * box.half_size.x() * box.half_size.y(), 12, 1e-9);
}

}  // namespace
// Points chain into one group through neighbours within the gap, even when
// the group's ends are far apart; groups and their points come in a fixed
// order (first point, then breadth first).
TEST(ChainedGroups, SingleLinkageInAFixedOrder) {
  const std::vector<Vec2> points = {{0, 0}, {5, 0}, {0.1, 0}, {5.1, 0}, {0.2, 0}, {9, 9}, {0.3, 0}};
  const auto groups = ChainedGroups(points, 0.15);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0], (std::vector<size_t>{0, 2, 4, 6}));
  EXPECT_EQ(groups[1], (std::vector<size_t>{1, 3}));
  EXPECT_EQ(groups[2], (std::vector<size_t>{5}));
  EXPECT_EQ(ChainedGroups(points, 0.05).size(), points.size());
  EXPECT_EQ(ChainedGroups(points, 100).size(), 1u);
  EXPECT_TRUE(ChainedGroups({}, 1).empty());
}

}  // namespace openplace
