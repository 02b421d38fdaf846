#include "openplace/geometry/polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace openplace {
namespace {
double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
}  // namespace

std::array<Vec2, 4> OrientedRect::Corners() const {
  const Vec2 u(std::cos(yaw), std::sin(yaw));
  const Vec2 v(-u.y(), u.x());
  const Vec2 du = u * half_size.x(), dv = v * half_size.y();
  return {center - du - dv, center + du - dv, center + du + dv, center - du + dv};
}

// Both shoelace sums run relative to the first vertex: with survey
// coordinates (10^6 m) the products x * y would otherwise be ~10^12 and
// cancel away every digit of a room's area.
double SignedArea(const Polygon2& polygon) {
  double twice = 0;
  const size_t n = polygon.size();
  if (n == 0) return 0;
  const Vec2 o = polygon[0];
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = polygon[i] - o;
    const Vec2 b = polygon[(i + 1) % n] - o;
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

double Area(const Polygon2& polygon) { return std::abs(SignedArea(polygon)); }

Vec2 Centroid(const Polygon2& polygon) {
  const size_t n = polygon.size();
  if (n == 0) return Vec2::Zero();
  double twice_area = 0;
  Vec2 acc = Vec2::Zero();
  const Vec2 o = polygon[0];
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = polygon[i] - o;
    const Vec2 b = polygon[(i + 1) % n] - o;
    const double c = a.x() * b.y() - b.x() * a.y();
    twice_area += c;
    acc += (a + b) * c;
  }
  if (std::abs(twice_area) < 1e-12) {
    Vec2 mean = Vec2::Zero();
    for (const Vec2& p : polygon) mean += p;
    return mean / static_cast<double>(n);
  }
  return o + acc / (3.0 * twice_area);
}

Box2 Bounds(const Polygon2& polygon) {
  Box2 box;
  if (polygon.empty()) return box;
  box.min = box.max = polygon[0];
  for (const Vec2& p : polygon) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

void MakeCounterClockwise(Polygon2& polygon) {
  if (SignedArea(polygon) < 0) std::reverse(polygon.begin(), polygon.end());
}

Polygon2 Simplified(const Polygon2& polygon, double tolerance) {
  Polygon2 out = polygon;
  bool changed = true;
  while (changed && out.size() >= 3) {
    changed = false;
    for (size_t i = 0; i < out.size() && out.size() >= 3; ++i) {
      const Vec2& prev = out[(i + out.size() - 1) % out.size()];
      const Vec2& cur = out[i];
      const Vec2& next = out[(i + 1) % out.size()];
      const double len = (next - prev).norm();
      const bool duplicate = (cur - prev).norm() <= tolerance;
      const bool collinear =
          len > 0 && std::abs(Cross(prev, cur, next)) / len <= tolerance && (cur - prev).dot(next - cur) >= 0;
      if (duplicate || collinear) {
        out.erase(out.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        --i;
      }
    }
  }
  return out;
}

bool PointInPolygon(const Polygon2& polygon, const Vec2& p) {
  bool inside = false;
  const size_t n = polygon.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double DistanceToSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - p).norm();
}

double DistanceToBoundary(const Polygon2& polygon, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < polygon.size(); ++i) {
    best = std::min(best, DistanceToSegment(polygon[i], polygon[(i + 1) % polygon.size()], p));
  }
  return best;
}

bool SegmentsCrossProperly(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(c, d, a), d2 = Cross(c, d, b);
  const double d3 = Cross(a, b, c), d4 = Cross(a, b, d);
  const double eps = 1e-12 * std::max({1.0, (b - a).squaredNorm(), (d - c).squaredNorm()});
  return ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps));
}

bool IsSimple(const Polygon2& polygon) {
  const size_t n = polygon.size();
  if (n < 3 || Area(polygon) <= 0) return false;
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % n];
    if ((b - a).norm() == 0) return false;
    for (size_t j = i + 1; j < n; ++j) {
      const Vec2& c = polygon[j];
      const Vec2& d = polygon[(j + 1) % n];
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) {
        // Adjacent edges fold back onto each other when they are collinear
        // and point in opposite directions.
        const Vec2& shared = (j == i + 1) ? b : a;
        const Vec2& other_i = (j == i + 1) ? a : b;
        const Vec2& other_j = (j == i + 1) ? d : c;
        if (std::abs(Cross(shared, other_i, other_j)) < 1e-12 && (other_i - shared).dot(other_j - shared) > 0) {
          return false;
        }
        continue;
      }
      if (SegmentsCrossProperly(a, b, c, d)) return false;
      // Touching: a vertex of one edge lies on the other edge.
      if (DistanceToSegment(c, d, a) < 1e-9 || DistanceToSegment(c, d, b) < 1e-9 || DistanceToSegment(a, b, c) < 1e-9 ||
          DistanceToSegment(a, b, d) < 1e-9) {
        return false;
      }
    }
  }
  return true;
}

bool RectInsidePolygon(const OrientedRect& rect, const Polygon2& polygon) {
  // Shrink a hair so that rectangles flush against a wall still count.
  OrientedRect inner = rect;
  inner.half_size = (rect.half_size.array() - 1e-6).max(0.0).matrix();
  const auto corners = inner.Corners();
  for (const Vec2& c : corners) {
    if (!PointInPolygon(polygon, c)) return false;
  }
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % polygon.size()];
    for (int k = 0; k < 4; ++k) {
      if (SegmentsCrossProperly(a, b, corners[k], corners[(k + 1) % 4])) return false;
    }
  }
  // A reflex vertex of the polygon strictly inside the rectangle.
  const Vec2 u(std::cos(rect.yaw), std::sin(rect.yaw));
  const Vec2 v(-u.y(), u.x());
  for (const Vec2& p : polygon) {
    const Vec2 d = p - rect.center;
    if (std::abs(d.dot(u)) < inner.half_size.x() && std::abs(d.dot(v)) < inner.half_size.y()) {
      return false;
    }
  }
  return true;
}

bool RectsOverlap(const OrientedRect& a, const OrientedRect& b) {
  const auto ca = a.Corners();
  const auto cb = b.Corners();
  const Vec2 axes[4] = {Vec2(std::cos(a.yaw), std::sin(a.yaw)), Vec2(-std::sin(a.yaw), std::cos(a.yaw)),
                        Vec2(std::cos(b.yaw), std::sin(b.yaw)), Vec2(-std::sin(b.yaw), std::cos(b.yaw))};
  for (const Vec2& axis : axes) {
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (int k = 0; k < 4; ++k) {
      const double pa = ca[k].dot(axis), pb = cb[k].dot(axis);
      amin = std::min(amin, pa);
      amax = std::max(amax, pa);
      bmin = std::min(bmin, pb);
      bmax = std::max(bmax, pb);
    }
    if (amax <= bmin + 1e-9 || bmax <= amin + 1e-9) return false;
  }
  return true;
}

OrientedRect Grown(const OrientedRect& rect, double margin) {
  OrientedRect out = rect;
  out.half_size = (rect.half_size.array() + margin).max(0.0).matrix();
  return out;
}

Polygon2 RectPolygon(double x0, double y0, double x1, double y1) {
  return {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
}

Polygon2 ClipToHalfPlane(const Polygon2& polygon, const Vec2& point, const Vec2& inward) {
  Polygon2 out;
  const size_t n = polygon.size();
  const auto side = [&](const Vec2& v) { return (v - point).dot(inward); };
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % n];
    const double da = side(a), db = side(b);
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  if (out.size() < 3 || Area(out) <= 0) return {};
  return Simplified(out);
}

}  // namespace openplace

namespace openplace {

Polygon2 ConvexHull(std::vector<Vec2> points) {
  std::sort(points.begin(), points.end(),
            [](const Vec2& a, const Vec2& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  const auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  Polygon2 hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper hull
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

OrientedRect MinAreaRect(const std::vector<Vec2>& points) {
  OrientedRect best;
  const Polygon2 hull = ConvexHull(points);
  if (hull.empty()) return best;
  if (hull.size() < 3) {
    const Vec2 a = hull.front(), b = hull.back();
    best.center = 0.5 * (a + b);
    best.half_size = {0.5 * (b - a).norm(), 0};
    best.yaw = (b - a).norm() > 0 ? std::atan2(b.y() - a.y(), b.x() - a.x()) : 0;
    return best;
  }
  // The optimal rectangle has a side on a hull edge (Freeman and Shapira 1975).
  double best_area = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2 edge = hull[(i + 1) % hull.size()] - hull[i];
    if (edge.norm() <= 0) continue;
    const Vec2 u = edge.normalized();
    const Vec2 v(-u.y(), u.x());
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (const Vec2& p : hull) {
      u0 = std::min(u0, p.dot(u));
      u1 = std::max(u1, p.dot(u));
      v0 = std::min(v0, p.dot(v));
      v1 = std::max(v1, p.dot(v));
    }
    const double area = (u1 - u0) * (v1 - v0);
    if (area < best_area - 1e-12) {
      best_area = area;
      best.center = u * (0.5 * (u0 + u1)) + v * (0.5 * (v0 + v1));
      best.half_size = {0.5 * (u1 - u0), 0.5 * (v1 - v0)};
      best.yaw = std::atan2(u.y(), u.x());
    }
  }
  if (best.half_size.x() < best.half_size.y()) {  // long side along the rectangle's x
    std::swap(best.half_size.x(), best.half_size.y());
    best.yaw += M_PI / 2;
  }
  return best;
}

std::vector<std::vector<size_t>> ChainedGroups(const std::vector<Vec2>& points, double max_gap) {
  std::vector<std::vector<size_t>> groups;
  std::vector<bool> seen(points.size(), false);
  for (size_t first = 0; first < points.size(); ++first) {
    if (seen[first]) continue;
    std::vector<size_t> group{first};
    seen[first] = true;
    for (size_t k = 0; k < group.size(); ++k) {
      for (size_t j = 0; j < points.size(); ++j) {
        if (!seen[j] && (points[j] - points[group[k]]).norm() <= max_gap) seen[j] = true, group.push_back(j);
      }
    }
    groups.push_back(std::move(group));
  }
  return groups;
}

}  // namespace openplace
