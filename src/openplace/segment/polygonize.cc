#include "openplace/segment/polygonize.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace openplace {
namespace {

void DouglasPeucker(const Polygon2& pts, size_t a, size_t b, double tol, std::vector<bool>& keep) {
  if (b <= a + 1) return;
  double best = -1;
  size_t index = a;
  for (size_t i = a + 1; i < b; ++i) {
    const double d = DistanceToSegment(pts[a], pts[b], pts[i]);
    if (d > best) {
      best = d;
      index = i;
    }
  }
  if (best > tol) {
    keep[index] = true;
    DouglasPeucker(pts, a, index, tol, keep);
    DouglasPeucker(pts, index, b, tol, keep);
  }
}

}  // namespace

Polygon2 SimplifyPolygon(const Polygon2& polygon, double tolerance) {
  const size_t n = polygon.size();
  if (n <= 4 || tolerance <= 0) return polygon;
  // Split the ring at vertex 0 and the vertex farthest from it.
  size_t far = 0;
  double best = -1;
  for (size_t i = 1; i < n; ++i) {
    const double d = (polygon[i] - polygon[0]).norm();
    if (d > best) {
      best = d;
      far = i;
    }
  }
  Polygon2 ring(polygon.begin(), polygon.end());
  ring.push_back(polygon[0]);
  std::vector<bool> keep(ring.size(), false);
  keep[0] = keep[far] = keep[n] = true;
  DouglasPeucker(ring, 0, far, tolerance, keep);
  DouglasPeucker(ring, far, n, tolerance, keep);
  Polygon2 out;
  for (size_t i = 0; i < n; ++i) {
    if (keep[i]) out.push_back(ring[i]);
  }
  return out;
}

namespace {

struct CellBox {
  int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1, y1 = -1;  // inclusive
};

// The region's cells lie in `box` (cells outside it are not the region).
Polygon2 TraceInBox(const LabelGrid& labels, int32_t id, double tolerance_m, const CellBox& box) {
  const GridSpec& spec = labels.spec;
  const int w = spec.width, h = spec.height;
  if (box.x1 < box.x0 || box.y1 < box.y0) return {};
  auto in = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && labels.at(x, y) == id; };
  // Directed boundary edges between corner vertices, region on the left:
  // for each cell side whose neighbour is outside the region.
  // Vertex (i, j) is the corner at (origin_x + i * cell, origin_y + j * cell).
  std::unordered_map<int64_t, std::vector<int64_t>> next;  // start vertex -> end vertices
  auto key = [&](int i, int j) { return static_cast<int64_t>(j) * (w + 1) + i; };
  size_t edges = 0;
  for (int y = box.y0; y <= box.y1; ++y) {
    for (int x = box.x0; x <= box.x1; ++x) {
      if (!in(x, y)) continue;
      if (!in(x, y - 1)) next[key(x, y)].push_back(key(x + 1, y)), ++edges;          // bottom, left to right
      if (!in(x + 1, y)) next[key(x + 1, y)].push_back(key(x + 1, y + 1)), ++edges;  // right, upwards
      if (!in(x, y + 1)) next[key(x + 1, y + 1)].push_back(key(x, y + 1)), ++edges;  // top, right to left
      if (!in(x - 1, y)) next[key(x, y + 1)].push_back(key(x, y)), ++edges;          // left, downwards
    }
  }
  if (edges == 0) return {};
  // Chain into loops; at a vertex with two ways out, turn left (keeps the
  // region 4-connected and the loops simple).
  std::vector<Polygon2> loops;
  auto coords = [&](int64_t v) {
    return std::pair<int, int>(static_cast<int>(v % (w + 1)), static_cast<int>(v / (w + 1)));
  };
  while (!next.empty()) {
    auto it = next.begin();
    const int64_t start = it->first;
    int64_t prev = start, cur = it->second.back();
    it->second.pop_back();
    if (it->second.empty()) next.erase(it);
    std::vector<int64_t> loop = {start};
    while (cur != start) {
      loop.push_back(cur);
      auto out = next.find(cur);
      if (out == next.end()) break;  // cannot happen on a closed boundary
      size_t choice = 0;
      if (out->second.size() > 1) {
        const auto [px, py] = coords(prev);
        const auto [cx, cy] = coords(cur);
        const int dx = cx - px, dy = cy - py;
        for (size_t k = 0; k < out->second.size(); ++k) {
          const auto [nx, ny] = coords(out->second[k]);
          const int ex = nx - cx, ey = ny - cy;
          if (dx * ey - dy * ex > 0) choice = k;  // left turn
        }
      }
      const int64_t nv = out->second[choice];
      out->second.erase(out->second.begin() + static_cast<std::ptrdiff_t>(choice));
      if (out->second.empty()) next.erase(out);
      prev = cur;
      cur = nv;
    }
    Polygon2 poly;
    for (int64_t v : loop) {
      const auto [i, j] = coords(v);
      poly.emplace_back(spec.origin_x + i * spec.cell_m, spec.origin_y + j * spec.cell_m);
    }
    loops.push_back(std::move(poly));
  }
  // The outer boundary of the largest part is the loop of largest positive area.
  const Polygon2* best = nullptr;
  double best_area = 0;
  for (const Polygon2& loop : loops) {
    const double a = SignedArea(loop);
    if (a > best_area) {
      best_area = a;
      best = &loop;
    }
  }
  if (best == nullptr) return {};
  Polygon2 outline = Simplified(*best, 1e-9);
  Polygon2 simple = SimplifyPolygon(outline, tolerance_m);
  simple = Simplified(simple, 1e-9);
  if (simple.size() >= 3 && IsSimple(simple) && Area(simple) > 0.5 * Area(outline)) return simple;
  return outline;
}

std::vector<CellBox> RegionBoxes(const LabelGrid& labels, int32_t max_id) {
  std::vector<CellBox> boxes(static_cast<size_t>(std::max(0, max_id)) + 1);
  for (int y = 0; y < labels.height(); ++y) {
    for (int x = 0; x < labels.width(); ++x) {
      const int32_t id = labels.at(x, y);
      if (id <= 0 || id > max_id) continue;
      CellBox& b = boxes[static_cast<size_t>(id)];
      b.x0 = std::min(b.x0, x);
      b.y0 = std::min(b.y0, y);
      b.x1 = std::max(b.x1, x);
      b.y1 = std::max(b.y1, y);
    }
  }
  return boxes;
}

}  // namespace

Polygon2 TraceRegion(const LabelGrid& labels, int32_t id, double tolerance_m) {
  if (id <= 0) return {};
  return TraceInBox(labels, id, tolerance_m, RegionBoxes(labels, id)[static_cast<size_t>(id)]);
}

std::vector<Polygon2> TraceRegions(const LabelGrid& labels, int32_t max_id, double tolerance_m) {
  const std::vector<CellBox> boxes = RegionBoxes(labels, max_id);
  std::vector<Polygon2> out;
  for (int32_t id = 1; id <= max_id; ++id)
    out.push_back(TraceInBox(labels, id, tolerance_m, boxes[static_cast<size_t>(id)]));
  return out;
}

void RasterizePolygon(const Polygon2& polygon, int32_t value, LabelGrid& grid) {
  const GridSpec& spec = grid.spec;
  const size_t n = polygon.size();
  if (n < 3) return;
  const Box2 b = Bounds(polygon);
  const int y0 = std::max(0, spec.CellY(b.min.y()) - 1), y1 = std::min(spec.height - 1, spec.CellY(b.max.y()) + 1);
  std::vector<double> xs;
  for (int y = y0; y <= y1; ++y) {
    const double wy = spec.origin_y + (y + 0.5) * spec.cell_m;
    xs.clear();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const Vec2& a = polygon[i];
      const Vec2& c = polygon[j];
      if ((a.y() > wy) != (c.y() > wy)) xs.push_back(a.x() + (wy - a.y()) * (c.x() - a.x()) / (c.y() - a.y()));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      // Cells whose centre x lies in [xs[k], xs[k+1]).
      const int xa = std::max(0, static_cast<int>(std::ceil((xs[k] - spec.origin_x) / spec.cell_m - 0.5)));
      const int xb =
          std::min(spec.width - 1, static_cast<int>(std::ceil((xs[k + 1] - spec.origin_x) / spec.cell_m - 0.5)) - 1);
      for (int x = xa; x <= xb; ++x) grid.at(x, y) = value;
    }
  }
}

}  // namespace openplace
