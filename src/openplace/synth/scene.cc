#include "openplace/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "openplace/synth/catalogue.h"
#include "openplace/synth/walls.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace::synth {

void SceneOptions::Check() const {
  Require(interior_wall_thickness_m >= 0.05 && interior_wall_thickness_m <= 0.5,
          "interior wall thickness must be in [0.05, 0.5] m");
  Require(exterior_wall_thickness_m >= 0.05 && exterior_wall_thickness_m <= 0.6,
          "exterior wall thickness must be in [0.05, 0.6] m");
  Require(wall_cavity_m >= 0 && wall_cavity_m <= 0.4, "wall cavity must be in [0, 0.4] m");
  Require(grid_cell_m >= 0.1 && grid_cell_m <= 5, "grid cell must be in [0.1, 5] m");
}

Eigen::Vector3f Solid::ToLocal(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f d = p - center;
  return {cos_yaw * d.x() + sin_yaw * d.y(), -sin_yaw * d.x() + cos_yaw * d.y(), d.z()};
}

Eigen::Vector3f Solid::ToWorldDirection(const Eigen::Vector3f& d) const {
  return {cos_yaw * d.x() - sin_yaw * d.y(), sin_yaw * d.x() + cos_yaw * d.y(), d.z()};
}

namespace {
constexpr float kEps = 1e-5f;

// Ray against a solid: nearest entry t > t_min, with the world normal.
bool Intersect(const Solid& s, const std::vector<Polygon2>& polys, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
               float& t_out, Eigen::Vector3f& n_out) {
  switch (s.shape) {
    case Solid::Shape::kBox: {
      const Eigen::Vector3f ol = s.ToLocal(o);
      const Eigen::Vector3f dl(s.cos_yaw * d.x() + s.sin_yaw * d.y(), -s.sin_yaw * d.x() + s.cos_yaw * d.y(), d.z());
      float t_near = -std::numeric_limits<float>::infinity(), t_far = std::numeric_limits<float>::infinity();
      int axis = -1;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(dl[k]) < 1e-12f) {
          if (std::abs(ol[k]) > s.half[k]) return false;
          continue;
        }
        const float inv = 1.0f / dl[k];
        float t1 = (-s.half[k] - ol[k]) * inv, t2 = (s.half[k] - ol[k]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_near) {
          t_near = t1;
          axis = k;
        }
        t_far = std::min(t_far, t2);
        if (t_near > t_far) return false;
      }
      if (axis < 0 || t_near <= kEps) return false;
      Eigen::Vector3f nl = Eigen::Vector3f::Zero();
      nl[axis] = dl[axis] > 0 ? -1.0f : 1.0f;
      t_out = t_near;
      n_out = s.ToWorldDirection(nl);
      return true;
    }
    case Solid::Shape::kCylinder: {
      // A vertical cylinder is symmetric about its axis: no rotation needed.
      const Eigen::Vector3f ol = o - s.center;
      const float r = s.half.x(), hz = s.half.z();
      float best = std::numeric_limits<float>::infinity();
      Eigen::Vector3f normal(0, 0, 1);
      const float a = d.x() * d.x() + d.y() * d.y();
      if (a > 1e-12f) {
        const float b = 2 * (ol.x() * d.x() + ol.y() * d.y());
        const float c = ol.x() * ol.x() + ol.y() * ol.y() - r * r;
        const float disc = b * b - 4 * a * c;
        if (disc >= 0) {
          const float t = (-b - std::sqrt(disc)) / (2 * a);
          if (t > kEps && std::abs(ol.z() + t * d.z()) <= hz) {
            best = t;
            normal = Eigen::Vector3f(ol.x() + t * d.x(), ol.y() + t * d.y(), 0) / r;
          }
        }
      }
      if (std::abs(d.z()) > 1e-12f && std::abs(ol.z()) > hz) {
        const float zc = ol.z() > 0 ? hz : -hz;
        const float t = (zc - ol.z()) / d.z();
        const float x = ol.x() + t * d.x(), y = ol.y() + t * d.y();
        if (t > kEps && t < best && x * x + y * y <= r * r) {
          best = t;
          normal = Eigen::Vector3f(0, 0, ol.z() > 0 ? 1.0f : -1.0f);
        }
      }
      if (!std::isfinite(best)) return false;
      t_out = best;
      n_out = normal;
      return true;
    }
    case Solid::Shape::kSlab: {
      const float zlo = s.center.z() - s.half.z(), zhi = s.center.z() + s.half.z();
      float zc;
      if (o.z() > zhi && d.z() < 0)
        zc = zhi;
      else if (o.z() < zlo && d.z() > 0)
        zc = zlo;
      else
        return false;
      const float t = (zc - o.z()) / d.z();
      if (t <= kEps) return false;
      const Vec2 p(o.x() + t * d.x(), o.y() + t * d.y());
      if (!PointInPolygon(polys[s.slab_polygon], p)) return false;
      t_out = t;
      n_out = Eigen::Vector3f(0, 0, zc == zhi ? 1.0f : -1.0f);
      return true;
    }
  }
  return false;
}

Box2 SolidBounds(const Solid& s, const std::vector<Polygon2>& polys) {
  if (s.shape == Solid::Shape::kSlab) return Bounds(polys[s.slab_polygon]);
  const float ex = std::abs(s.cos_yaw) * s.half.x() + std::abs(s.sin_yaw) * s.half.y();
  const float ey = std::abs(s.sin_yaw) * s.half.x() + std::abs(s.cos_yaw) * s.half.y();
  const float rx = s.shape == Solid::Shape::kCylinder ? s.half.x() : ex;
  const float ry = s.shape == Solid::Shape::kCylinder ? s.half.x() : ey;
  return {Vec2(s.center.x() - rx, s.center.y() - ry), Vec2(s.center.x() + rx, s.center.y() + ry)};
}

}  // namespace

std::vector<int> FloorScene::CellsOf(const Solid& s) const {
  const Box2 b = SolidBounds(s, slab_polygons);
  const int x0 = std::clamp(static_cast<int>((b.min.x() - min.x()) / cell_), 0, nx_ - 1);
  const int x1 = std::clamp(static_cast<int>((b.max.x() - min.x()) / cell_), 0, nx_ - 1);
  const int y0 = std::clamp(static_cast<int>((b.min.y() - min.y()) / cell_), 0, ny_ - 1);
  const int y1 = std::clamp(static_cast<int>((b.max.y() - min.y()) / cell_), 0, ny_ - 1);
  std::vector<int> cells;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) cells.push_back(y * nx_ + x);
  return cells;
}

void FloorScene::Finalize(double cell_m) {
  cell_ = cell_m;
  bool first = true;
  for (const Solid& s : solids) {
    const Box2 b = SolidBounds(s, slab_polygons);
    if (first) {
      min = b.min;
      max = b.max;
      first = false;
    }
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
  min.array() -= 0.01;
  max.array() += 0.01;
  nx_ = std::max(1, static_cast<int>(std::ceil((max.x() - min.x()) / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((max.y() - min.y()) / cell_)));
  Require(static_cast<int64_t>(nx_) * ny_ <= 50'000'000, "scene grid too large; the building is too big");
  // Counting sort of (cell, solid) pairs into a compact table.
  std::vector<uint32_t> counts(static_cast<size_t>(nx_) * ny_ + 1, 0);
  std::vector<std::vector<int>> cells_of(solids.size());
  for (size_t i = 0; i < solids.size(); ++i) {
    cells_of[i] = CellsOf(solids[i]);
    for (int c : cells_of[i]) ++counts[c + 1];
  }
  for (size_t c = 1; c < counts.size(); ++c) counts[c] += counts[c - 1];
  cell_start_ = counts;
  cell_items_.assign(counts.back(), 0);
  std::vector<uint32_t> fill(counts.begin(), counts.end() - 1);
  for (size_t i = 0; i < solids.size(); ++i) {
    for (int c : cells_of[i]) cell_items_[fill[c]++] = static_cast<uint32_t>(i);
  }
}

std::optional<Hit> FloorScene::Cast(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_max,
                                    std::vector<uint32_t>& stamp, uint32_t& ray_id) const {
  if (++ray_id == 0) {  // wrapped: clear the stamps
    std::fill(stamp.begin(), stamp.end(), 0);
    ray_id = 1;
  }
  // Clip the ray's xy projection to the grid.
  float t0 = 0, t1 = t_max;
  for (int k = 0; k < 2; ++k) {
    const float lo = static_cast<float>(min[k]), hi = static_cast<float>(max[k]);
    if (std::abs(d[k]) < 1e-12f) {
      if (o[k] < lo || o[k] > hi) return std::nullopt;
      continue;
    }
    float a = (lo - o[k]) / d[k], b = (hi - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1) return std::nullopt;
  const float cell = static_cast<float>(cell_);
  const float px = o.x() + t0 * d.x() - static_cast<float>(min.x());
  const float py = o.y() + t0 * d.y() - static_cast<float>(min.y());
  int ix = std::clamp(static_cast<int>(px / cell), 0, nx_ - 1);
  int iy = std::clamp(static_cast<int>(py / cell), 0, ny_ - 1);
  const int sx = d.x() > 0 ? 1 : -1, sy = d.y() > 0 ? 1 : -1;
  const float inf = std::numeric_limits<float>::infinity();
  const float ox = o.x() - static_cast<float>(min.x()), oy = o.y() - static_cast<float>(min.y());
  float tmx = std::abs(d.x()) < 1e-12f ? inf : ((ix + (sx > 0 ? 1 : 0)) * cell - ox) / d.x();
  float tmy = std::abs(d.y()) < 1e-12f ? inf : ((iy + (sy > 0 ? 1 : 0)) * cell - oy) / d.y();
  const float tdx = std::abs(d.x()) < 1e-12f ? inf : cell / std::abs(d.x());
  const float tdy = std::abs(d.y()) < 1e-12f ? inf : cell / std::abs(d.y());
  Hit best;
  best.t = inf;
  for (;;) {
    const int c = iy * nx_ + ix;
    for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const uint32_t si = cell_items_[k];
      if (stamp[si] == ray_id) continue;
      stamp[si] = ray_id;
      float t;
      Eigen::Vector3f n;
      if (Intersect(solids[si], slab_polygons, o, d, t, n) && t < best.t) {
        best.t = t;
        best.solid = static_cast<int>(si);
        best.normal = n;
      }
    }
    const float exit = std::min(tmx, tmy);
    if (best.t <= exit || exit > t1) break;
    if (tmx < tmy) {
      ix += sx;
      tmx += tdx;
      if (ix < 0 || ix >= nx_) break;
    } else {
      iy += sy;
      tmy += tdy;
      if (iy < 0 || iy >= ny_) break;
    }
  }
  if (best.solid < 0 || best.t > t_max) return std::nullopt;
  return best;
}

bool FloorScene::InsideAnySolid(const Eigen::Vector3f& p, float depth, int except) const {
  const int ix = static_cast<int>((p.x() - min.x()) / cell_), iy = static_cast<int>((p.y() - min.y()) / cell_);
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;
  const int c = iy * nx_ + ix;
  for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const int si = static_cast<int>(cell_items_[k]);
    if (si == except) continue;
    const Solid& s = solids[si];
    if (s.shape == Solid::Shape::kSlab) {
      if (std::abs(p.z() - s.center.z()) < s.half.z() - depth &&
          PointInPolygon(slab_polygons[s.slab_polygon], Vec2(p.x(), p.y()))) {
        return true;
      }
      continue;
    }
    const Eigen::Vector3f l = s.ToLocal(p);
    if (std::abs(l.z()) >= s.half.z() - depth) continue;
    if (s.shape == Solid::Shape::kBox) {
      if (std::abs(l.x()) < s.half.x() - depth && std::abs(l.y()) < s.half.y() - depth) return true;
    } else if (std::hypot(l.x(), l.y()) < s.half.x() - depth) {
      return true;
    }
  }
  return false;
}

float DistanceToSurface(const Solid& s, const std::vector<Polygon2>& polys, const Eigen::Vector3f& p) {
  if (s.shape == Solid::Shape::kSlab) {
    const float dz =
        std::min(std::abs(p.z() - (s.center.z() + s.half.z())), std::abs(p.z() - (s.center.z() - s.half.z())));
    const Vec2 q(p.x(), p.y());
    if (PointInPolygon(polys[s.slab_polygon], q)) return dz;
    const double b = DistanceToBoundary(polys[s.slab_polygon], q);
    return static_cast<float>(std::sqrt(b * b + dz * dz));
  }
  const Eigen::Vector3f l = s.ToLocal(p);
  if (s.shape == Solid::Shape::kBox) {
    const Eigen::Vector3f q = l.cwiseAbs() - s.half;
    const float outside = q.cwiseMax(0.0f).norm();
    const float inside = std::min(q.maxCoeff(), 0.0f);
    return std::abs(outside + inside);
  }
  const float dr = std::hypot(l.x(), l.y()) - s.half.x();
  const float dz = std::abs(l.z()) - s.half.z();
  const float outside = std::hypot(std::max(dr, 0.0f), std::max(dz, 0.0f));
  const float inside = std::min(std::max(dr, dz), 0.0f);
  return std::abs(outside + inside);
}

namespace {

Rgb8 Vary(Rgb8 base, Rng& rng, int amount) {
  auto ch = [&](uint8_t v) {
    return static_cast<uint8_t>(std::clamp(static_cast<int>(v) + rng.Int(-amount, amount), 0, 255));
  };
  return {ch(base.r), ch(base.g), ch(base.b)};
}

Rgb8 FloorColor(const std::string& type, Rng& rng) {
  if (type == "bathroom" || type == "kitchen" || type == "laundry room") return Vary({200, 200, 195}, rng, 15);
  if (type == "corridor" || type == "office") return Vary({150, 140, 130}, rng, 20);
  return Vary({170, 125, 85}, rng, 20);
}

Solid MakeBox(const Vec2& center_xy, double z0, double z1, double half_len, double half_depth, double yaw, int label,
              int instance, Rgb8 color) {
  Solid s;
  s.shape = Solid::Shape::kBox;
  s.center = Eigen::Vector3f(static_cast<float>(center_xy.x()), static_cast<float>(center_xy.y()),
                             static_cast<float>(0.5 * (z0 + z1)));
  s.half = Eigen::Vector3f(static_cast<float>(half_len), static_cast<float>(half_depth),
                           static_cast<float>(0.5 * (z1 - z0)));
  s.cos_yaw = static_cast<float>(std::cos(yaw));
  s.sin_yaw = static_cast<float>(std::sin(yaw));
  s.label = label;
  s.instance = instance;
  s.color = color;
  return s;
}

struct Opening {
  double u0, u1, z0, z1;  // along the wall from its start, height above the floor
};

// Complement of the openings covering u, within [0, height].
std::vector<std::pair<double, double>> SolidSpans(const std::vector<Opening>& openings, double u, double height) {
  std::vector<std::pair<double, double>> holes;
  for (const Opening& o : openings) {
    if (u > o.u0 && u < o.u1) holes.emplace_back(std::max(0.0, o.z0), std::min(height, o.z1));
  }
  std::sort(holes.begin(), holes.end());
  std::vector<std::pair<double, double>> spans;
  double z = 0;
  for (const auto& [a, b] : holes) {
    if (a > z + 1e-6) spans.emplace_back(z, a);
    z = std::max(z, b);
  }
  if (z < height - 1e-6) spans.emplace_back(z, height);
  return spans;
}

}  // namespace

namespace {

// The openings (closed doors, windows) cut into one wall piece, and their frames.
void PieceOpenings(const WallPiece& piece, const BuildingLayout& layout, const FloorInfo& floor, double t,
                   int32_t instance, Rng& color_rng, std::vector<Opening>& openings, std::vector<Solid>& frames) {
  const double height = floor.z_ceiling - floor.z_floor;
  const double len = piece.Length();
  const Vec2 u = (piece.b - piece.a) / len;
  const double yaw = std::atan2(u.y(), u.x());
  const Rgb8 frame_color = Vary({235, 232, 225}, color_rng, 8);
  auto add_frame = [&](double u0, double u1, double z0, double z1, double depth, int label) {
    const Vec2 c = piece.a + u * (0.5 * (u0 + u1));
    frames.push_back(MakeBox(c, floor.z_floor + z0, floor.z_floor + z1, 0.5 * (u1 - u0), 0.5 * depth, yaw, label,
                             instance, frame_color));
  };
  for (const DoorInfo& d : layout.doors) {
    if (d.floor != floor.index || d.open) continue;
    std::vector<int> rooms = {d.room_a};
    if (d.room_b != 0) rooms.push_back(d.room_b);
    std::sort(rooms.begin(), rooms.end());
    if (rooms != piece.rooms || DistanceToSegment(piece.a, piece.b, d.position) > std::max(0.2, t)) continue;
    const double uc = (d.position - piece.a).dot(u);
    const double u0 = std::max(0.0, uc - d.width / 2), u1 = std::min(len, uc + d.width / 2);
    if (u1 - u0 < 0.2) continue;
    const double h = std::min(d.height, height - 0.05);
    openings.push_back({u0, u1, -1.0, h});
    add_frame(u0, u0 + 0.05, 0, h, t + 0.04, kClassDoorFrame);
    add_frame(u1 - 0.05, u1, 0, h, t + 0.04, kClassDoorFrame);
    add_frame(u0, u1, h - 0.05, h, t + 0.04, kClassDoorFrame);
  }
  for (const WindowInfo& w : layout.windows) {
    if (w.floor != floor.index || !piece.exterior() || (w.room != 0 && w.room != piece.rooms[0]) ||
        DistanceToSegment(piece.a, piece.b, w.position) > 0.05) {
      continue;
    }
    const double uc = (w.position - piece.a).dot(u);
    const double u0 = std::max(0.05, uc - w.width / 2), u1 = std::min(len - 0.05, uc + w.width / 2);
    const double top = std::min(w.top, height - 0.05);
    if (u1 - u0 < 0.2 || top - w.sill < 0.2) continue;
    openings.push_back({u0, u1, w.sill, top});
    add_frame(u0 - 0.05, u1 + 0.05, w.sill - 0.04, w.sill, t + 0.08, kClassWindow);
    add_frame(u0, u1, top - 0.05, top, t, kClassWindow);
    add_frame(u0, u0 + 0.05, w.sill, top, t, kClassWindow);
    add_frame(u1 - 0.05, u1, w.sill, top, t, kClassWindow);
  }
}

// Walls, with openings and frames: one instance per wall piece, one for its frames.
void AddWalls(const BuildingLayout& layout, const FloorInfo& floor, const SceneOptions& options, const Rgb8& paint,
              Rng& color_rng, int32_t& instance, FloorScene& fs) {
  const double height = floor.z_ceiling - floor.z_floor;
  std::set<std::pair<int, int>> open_pairs;
  for (const DoorInfo& d : layout.doors) {
    if (d.floor == floor.index && d.open) open_pairs.insert(std::minmax(d.room_a, d.room_b));
  }
  for (const WallPiece& piece : WallPieces(layout, floor.index)) {
    if (piece.rooms.size() == 2 && open_pairs.count({piece.rooms[0], piece.rooms[1]})) continue;
    const double t = piece.exterior() ? options.exterior_wall_thickness_m : options.interior_wall_thickness_m;
    const double len = piece.Length();
    const Vec2 u = (piece.b - piece.a) / len;
    const double yaw = std::atan2(u.y(), u.x());
    std::vector<Opening> openings;
    std::vector<Solid> frames;
    PieceOpenings(piece, layout, floor, t, instance, color_rng, openings, frames);
    // Cut the wall box (extended by t/2 at both ends to close corners) at
    // the openings' edges; each stretch is solid outside its openings.
    std::vector<double> cuts = {-t / 2, len + t / 2};
    for (const Opening& o : openings) {
      cuts.push_back(o.u0);
      cuts.push_back(o.u1);
    }
    std::sort(cuts.begin(), cuts.end());
    const Vec2 normal(-u.y(), u.x());
    std::vector<std::pair<double, double>> leaves = {{0.0, t / 2}};  // (offset from the centre line, half depth)
    const double cavity = options.wall_cavity_m;
    if (cavity > 0 && t >= cavity + 2 * kMinCavityLeafM) {
      const double leaf = 0.5 * (t - cavity);
      leaves = {{-0.5 * (cavity + leaf), 0.5 * leaf}, {0.5 * (cavity + leaf), 0.5 * leaf}};
    }
    const int wall_instance = instance++;
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double a = cuts[k], b = cuts[k + 1];
      if (b - a < 1e-4) continue;
      for (const auto& [z0, z1] : SolidSpans(openings, 0.5 * (a + b), height)) {
        // A solid wall is one box on the centre line; a cavity wall two
        // leaves, one each side of the hollow.
        for (const auto& [offset, half_depth] : leaves) {
          Solid s = MakeBox(piece.a + u * (0.5 * (a + b)) + normal * offset, floor.z_floor + z0, floor.z_floor + z1,
                            0.5 * (b - a), half_depth, yaw, kClassWall, wall_instance, paint);
          s.sample_bottom = z0 > 1e-6;  // the underside of a lintel is visible
          s.sample_top = z1 < height - 1e-6 || !options.ceiling;
          fs.solids.push_back(s);
        }
      }
    }
    // Above a double-height room the wall goes on, without openings, to its
    // ceiling.
    double top = floor.z_ceiling;
    for (int id : piece.rooms) {
      const RoomInfo* room = layout.FindRoom(id);
      if (room != nullptr && room->z_ceiling) top = std::max(top, *room->z_ceiling);
    }
    if (top > floor.z_ceiling + 1e-6) {
      for (const auto& [offset, half_depth] : leaves) {
        Solid s = MakeBox(piece.a + u * (0.5 * len) + normal * offset, floor.z_ceiling, top, 0.5 * len + t / 2,
                          half_depth, yaw, kClassWall, wall_instance, paint);
        s.sample_bottom = false;
        s.sample_top = !options.ceiling;
        fs.solids.push_back(s);
      }
    }
    for (Solid& f : frames) {
      f.instance = instance;
      fs.solids.push_back(f);
    }
    if (!frames.empty()) ++instance;
  }
}

// Floor and ceiling slabs, one per room.
void AddSlabs(const BuildingLayout& layout, const FloorInfo& floor, const SceneOptions& options, Rng& color_rng,
              int32_t& instance, FloorScene& fs) {
  for (const RoomInfo& room : layout.rooms) {
    if (room.floor != floor.index) continue;
    fs.slab_polygons.push_back(room.polygon);
    Solid slab;
    slab.shape = Solid::Shape::kSlab;
    slab.slab_polygon = static_cast<int>(fs.slab_polygons.size()) - 1;
    slab.center = Eigen::Vector3f(0, 0, static_cast<float>(floor.z_floor - 0.075));
    slab.half = Eigen::Vector3f(0, 0, 0.075f);
    slab.label = kClassFloor;
    slab.instance = instance++;
    slab.color = FloorColor(room.type, color_rng);
    slab.sample_bottom = false;
    fs.solids.push_back(slab);
    if (options.ceiling) {
      slab.center.z() = static_cast<float>(room.z_ceiling.value_or(floor.z_ceiling) + 0.075);
      slab.label = kClassCeiling;
      slab.instance = instance++;
      slab.color = Vary({245, 245, 242}, color_rng, 4);
      slab.sample_bottom = true;
      slab.sample_top = false;
      fs.solids.push_back(slab);
    }
  }
}

// Furniture: each object's parts as boxes and cylinders, one instance per
// object. A category outside the catalogue gets a class of its own (added to
// `scene.class_names`, numbered on from `next_class`) and one box.
void AddFurniture(const BuildingLayout& layout, const FloorInfo& floor, uint64_t color_seed, int32_t& instance,
                  std::map<std::string, int>& extra_classes, int& next_class, Scene& scene, FloorScene& fs) {
  for (const ObjectInfo& o : layout.objects) {
    const RoomInfo* room = layout.FindRoom(o.room);
    const int object_floor = room ? room->floor : floor.index;
    if (object_floor != floor.index) continue;
    Rng rng(DeriveSeed(color_seed, 0x0B1EC7u + static_cast<uint64_t>(o.id)));
    const Rgb8 fabric = {static_cast<uint8_t>(rng.Int(40, 200)), static_cast<uint8_t>(rng.Int(40, 200)),
                         static_cast<uint8_t>(rng.Int(40, 200))};
    const CategorySpec* spec = FindCategory(o.category);
    int label;
    std::vector<PartSpec> parts;
    if (spec != nullptr) {
      label = *ClassOfCategory(o.category);
      parts = spec->parts;
    } else {
      auto it = extra_classes.find(o.category);
      if (it == extra_classes.end()) {
        it = extra_classes.emplace(o.category, next_class++).first;
        scene.class_names[it->second] = o.category;
      }
      label = it->second;
      parts = {{false, 0, 1, 0, 1, 0, 1, Material::kPlastic}};
    }
    const double c = std::cos(o.yaw), s = std::sin(o.yaw);
    const double base = o.center.z() - o.size.z() / 2;
    for (const PartSpec& part : parts) {
      const double lx = (0.5 * (part.x0 + part.x1) - 0.5) * o.size.x();
      const double ly = (0.5 * (part.y0 + part.y1) - 0.5) * o.size.y();
      const Vec2 center(o.center.x() + c * lx - s * ly, o.center.y() + s * lx + c * ly);
      const double hx = 0.5 * (part.x1 - part.x0) * o.size.x(), hy = 0.5 * (part.y1 - part.y0) * o.size.y();
      const double z0 = base + part.z0 * o.size.z(), z1 = base + part.z1 * o.size.z();
      if (hx <= 1e-4 || hy <= 1e-4 || z1 - z0 <= 1e-4) continue;
      Rgb8 color = part.material == Material::kFabric ? fabric : MaterialColor(part.material);
      color = Vary(color, rng, 10);
      Solid solid = MakeBox(center, z0, z1, hx, hy, o.yaw, label, instance, color);
      if (part.cylinder) {
        solid.shape = Solid::Shape::kCylinder;
        solid.half.x() = solid.half.y() = static_cast<float>(std::min(hx, hy));
      }
      solid.sample_bottom = z0 > floor.z_floor + 1e-3;
      fs.solids.push_back(solid);
    }
    ++instance;
  }
}

}  // namespace

Scene BuildScene(const BuildingLayout& layout, const SceneOptions& options, uint64_t color_seed) {
  options.Check();
  Require(!layout.floors.empty(), "layout has no floors");
  Scene scene;
  scene.class_names = ClassNames();
  int next_class = static_cast<int>(scene.class_names.rbegin()->first) + 1;
  std::map<std::string, int> extra_classes;
  Rng color_rng(DeriveSeed(color_seed, 0xC0105));
  const Rgb8 paint = Vary({226, 222, 212}, color_rng, 14);
  int32_t instance = 1;
  // Per floor, in this order (the colour draws and instance ids follow it): walls, slabs, furniture.
  for (const FloorInfo& floor : layout.floors) {
    FloorScene fs;
    fs.floor_index = floor.index;
    fs.z_floor = floor.z_floor;
    fs.z_ceiling = floor.z_ceiling;
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor == floor.index && r.z_ceiling) fs.z_ceiling = std::max(fs.z_ceiling, *r.z_ceiling);
    }
    AddWalls(layout, floor, options, paint, color_rng, instance, fs);
    AddSlabs(layout, floor, options, color_rng, instance, fs);
    AddFurniture(layout, floor, color_seed, instance, extra_classes, next_class, scene, fs);
    fs.Finalize(options.grid_cell_m);
    scene.floors.push_back(std::move(fs));
  }
  bool first = true;
  for (const FloorScene& fs : scene.floors) {
    const Eigen::Vector3d lo(fs.min.x(), fs.min.y(), fs.z_floor - 0.15);
    const Eigen::Vector3d hi(fs.max.x(), fs.max.y(), fs.z_ceiling + 0.15);
    scene.min = first ? lo : scene.min.cwiseMin(lo);
    scene.max = first ? hi : scene.max.cwiseMax(hi);
    first = false;
  }
  return scene;
}

}  // namespace openplace::synth
