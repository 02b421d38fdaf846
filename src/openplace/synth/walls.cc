#include "openplace/synth/walls.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace openplace::synth {

std::vector<WallPiece> WallPieces(const BuildingLayout& layout, int floor, double tol) {
  std::vector<const RoomInfo*> rooms;
  std::vector<Vec2> vertices;
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor != floor) continue;
    rooms.push_back(&r);
    vertices.insert(vertices.end(), r.polygon.begin(), r.polygon.end());
  }
  // Key: endpoints rounded to the tolerance, ordered.
  std::map<std::array<long long, 4>, WallPiece> pieces;
  auto quant = [&](double v) { return static_cast<long long>(std::llround(v / tol)); };
  for (const RoomInfo* room : rooms) {
    const Polygon2& poly = room->polygon;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
      const Vec2 d = b - a;
      const double len = d.norm();
      if (len < tol) continue;
      const Vec2 u = d / len;
      std::vector<double> cuts = {0.0, len};
      for (const Vec2& v : vertices) {
        const double t = (v - a).dot(u);
        if (t <= tol || t >= len - tol) continue;
        if (std::abs((v - a).x() * u.y() - (v - a).y() * u.x()) <= tol) cuts.push_back(t);
      }
      std::sort(cuts.begin(), cuts.end());
      for (size_t k = 0; k + 1 < cuts.size(); ++k) {
        if (cuts[k + 1] - cuts[k] <= tol) continue;
        Vec2 p = a + u * cuts[k], q = a + u * cuts[k + 1];
        std::array<long long, 4> key = {quant(p.x()), quant(p.y()), quant(q.x()), quant(q.y())};
        if (std::make_pair(key[2], key[3]) < std::make_pair(key[0], key[1])) {
          std::swap(p, q);
          key = {key[2], key[3], key[0], key[1]};
        }
        WallPiece& piece = pieces[key];
        if (piece.rooms.empty()) {
          piece.a = p;
          piece.b = q;
        }
        if (std::find(piece.rooms.begin(), piece.rooms.end(), room->id) == piece.rooms.end()) {
          piece.rooms.push_back(room->id);
        }
      }
    }
  }
  std::vector<WallPiece> out;
  out.reserve(pieces.size());
  for (auto& [key, piece] : pieces) {
    std::sort(piece.rooms.begin(), piece.rooms.end());
    out.push_back(std::move(piece));
  }
  return out;
}

std::vector<Segment2> SharedBoundary(const Polygon2& p, const Polygon2& q, double tol) {
  std::vector<Segment2> out;
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec2 a = p[i], b = p[(i + 1) % p.size()];
    const double len = (b - a).norm();
    if (len < tol) continue;
    const Vec2 u = (b - a) / len;
    for (size_t j = 0; j < q.size(); ++j) {
      const Vec2 c = q[j], d = q[(j + 1) % q.size()];
      auto off_line = [&](const Vec2& v) { return std::abs((v - a).x() * u.y() - (v - a).y() * u.x()); };
      if (off_line(c) > tol || off_line(d) > tol) continue;
      double t0 = (c - a).dot(u), t1 = (d - a).dot(u);
      if (t0 > t1) std::swap(t0, t1);
      const double lo = std::max(0.0, t0), hi = std::min(len, t1);
      if (hi - lo > tol) out.push_back({a + u * lo, a + u * hi});
    }
  }
  std::sort(out.begin(), out.end(), [](const Segment2& x, const Segment2& y) { return x.Length() > y.Length(); });
  return out;
}

}  // namespace openplace::synth
