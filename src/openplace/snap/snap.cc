#include "openplace/snap/snap.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "openplace/util/error.h"
#include "openplace/util/parallel.h"

namespace openplace {

void SnapOptions::Check() const {
  cameras.Check();
  render.Check();
  Require(room_margin_m >= 0 && room_margin_m < 2, "snap: room margin must be in [0, 2) m");
  Require(z_margin_m >= 0 && z_margin_m < 2, "snap: z margin must be in [0, 2) m");
  Require(threads >= 0, "snap: threads must be >= 0");
}

RoomPointIndex::RoomPointIndex(const PointCloud& cloud, const BuildingLayout& layout, double room_margin_m,
                               double z_margin_m)
    : cloud_(cloud), layout_(layout), margin_m_(room_margin_m), z_margin_m_(z_margin_m) {
  Require(cloud.size() < UINT32_MAX, "snap: clouds of more than 4 billion points are not supported");
  floors_.resize(layout.floors.size());
  std::vector<float> z0(layout.floors.size()), z1(layout.floors.size());
  for (size_t f = 0; f < layout.floors.size(); ++f) {
    const FloorInfo& floor = layout.floors[f];
    FloorBuckets& b = floors_[f];
    z0[f] = float(floor.z_floor - z_margin_m_);
    z1[f] = float(floor.z_ceiling + z_margin_m_);
    Box2 box{{1e300, 1e300}, {-1e300, -1e300}};
    for (const auto& room : layout.rooms) {
      if (room.floor != floor.index) continue;
      for (const auto& p : room.polygon) {
        box.min = box.min.cwiseMin(p);
        box.max = box.max.cwiseMax(p);
      }
    }
    if (box.min.x() > box.max.x()) continue;
    b.origin_x = box.min.x() - margin_m_ - b.cell_m;
    b.origin_y = box.min.y() - margin_m_ - b.cell_m;
    b.width = int(std::ceil((box.Width() + 2 * margin_m_) / b.cell_m)) + 3;
    b.height = int(std::ceil((box.Height() + 2 * margin_m_) / b.cell_m)) + 3;
    Require(size_t(b.width) * b.height < (size_t(1) << 28), "snap: rooms span an unreasonably large area");
    b.start.assign(size_t(b.width) * b.height + 1, 0);
  }
  // One pass over the cloud for all floors: count per cell, then a second
  // pass scatters indices (counting sort). A point in the overlap of two
  // floors' z ranges (the slab margin) goes to both.
  const auto cell_of = [&](size_t f, const Eigen::Vector3f& p) -> int64_t {
    const FloorBuckets& b = floors_[f];
    if (b.width == 0 || p.z() < z0[f] || p.z() > z1[f]) return -1;
    const float inv = float(1.0 / b.cell_m);
    const float fx = (p.x() - float(b.origin_x)) * inv, fy = (p.y() - float(b.origin_y)) * inv;
    if (fx < 0 || fy < 0 || fx >= float(b.width) || fy >= float(b.height)) return -1;
    return int64_t(int(fy)) * b.width + int(fx);
  };
  const size_t n = cloud.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t f = 0; f < floors_.size(); ++f) {
      const int64_t c = cell_of(f, cloud.positions[i]);
      if (c >= 0) ++floors_[f].start[size_t(c) + 1];
    }
  }
  std::vector<std::vector<uint32_t>> fill(floors_.size());
  for (size_t f = 0; f < floors_.size(); ++f) {
    FloorBuckets& b = floors_[f];
    if (b.width == 0) continue;
    for (size_t c = 1; c < b.start.size(); ++c) b.start[c] += b.start[c - 1];
    b.points.resize(b.start.back());
    fill[f].assign(b.start.begin(), b.start.end() - 1);
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t f = 0; f < floors_.size(); ++f) {
      const int64_t c = cell_of(f, cloud.positions[i]);
      if (c >= 0) floors_[f].points[fill[f][size_t(c)]++] = uint32_t(i);
    }
  }
}

RenderPoints RoomPointIndex::Gather(const RoomInfo& room) const {
  RenderPoints out;
  size_t f = 0;
  while (f < layout_.floors.size() && layout_.floors[f].index != room.floor) ++f;
  if (f == layout_.floors.size() || floors_[f].width == 0 || room.polygon.size() < 3) return out;
  const FloorBuckets& b = floors_[f];
  const Box2 box = Bounds(room.polygon);
  const int x0 = std::max(0, int(std::floor((box.min.x() - margin_m_ - b.origin_x) / b.cell_m)));
  const int y0 = std::max(0, int(std::floor((box.min.y() - margin_m_ - b.origin_y) / b.cell_m)));
  const int x1 = std::min(b.width - 1, int(std::floor((box.max.x() + margin_m_ - b.origin_x) / b.cell_m)));
  const int y1 = std::min(b.height - 1, int(std::floor((box.max.y() + margin_m_ - b.origin_y) / b.cell_m)));
  const bool colors = cloud_.has_colors(), labels = cloud_.has_labels();
  // The cells of the grown room: centre inside, or within the margin of the
  // outline (cells are 0.1 m, so the edge is that precise).
  std::vector<size_t> cells;
  size_t total = 0;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const Vec2 centre(b.origin_x + (x + 0.5) * b.cell_m, b.origin_y + (y + 0.5) * b.cell_m);
      if (!PointInPolygon(room.polygon, centre) && DistanceToBoundary(room.polygon, centre) > margin_m_) continue;
      const size_t cell = size_t(y) * b.width + x;
      cells.push_back(cell);
      total += b.start[cell + 1] - b.start[cell];
    }
  }
  out.positions.resize(total);
  if (colors) out.colors.resize(total);
  if (labels) out.labels.resize(total);
  size_t k = 0;
  for (const size_t cell : cells) {
    for (uint32_t j = b.start[cell]; j < b.start[cell + 1]; ++j, ++k) {
      const uint32_t i = b.points[j];
      out.positions[k] = cloud_.positions[i];
      if (colors) out.colors[k] = cloud_.colors[i];
      if (labels) out.labels[k] = cloud_.labels[i];
    }
  }
  return out;
}

namespace {

// Occupancy at camera height: counts of points within +-0.3 m of camera_z on
// a 5 cm grid, for the "inside furniture or a wall" test.
struct HeightBand {
  Box2 box;
  double cell_m = 0.05;
  int width = 0, height = 0;
  std::vector<uint16_t> counts;

  HeightBand(const RenderPoints& points, const Polygon2& room, double z, double margin) {
    box = Bounds(room);
    box.min -= Vec2(margin, margin);
    box.max += Vec2(margin, margin);
    width = int(std::ceil(box.Width() / cell_m)) + 1;
    height = int(std::ceil(box.Height() / cell_m)) + 1;
    counts.assign(size_t(width) * height, 0);
    for (const auto& p : points.positions) {
      if (std::abs(p.z() - z) > 0.3) continue;
      const int x = int((p.x() - box.min.x()) / cell_m), y = int((p.y() - box.min.y()) / cell_m);
      if (x >= 0 && y >= 0 && x < width && y < height && counts[size_t(y) * width + x] < 65535) {
        ++counts[size_t(y) * width + x];
      }
    }
  }
  // More than a few points (not a stray outlier) within `radius` of p.
  bool Blocked(const Vec2& p, double radius) const {
    const int r = int(std::ceil(radius / cell_m));
    const int cx = int((p.x() - box.min.x()) / cell_m), cy = int((p.y() - box.min.y()) / cell_m);
    int total = 0;
    for (int y = std::max(0, cy - r); y <= std::min(height - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(width - 1, cx + r); ++x) {
        const double dx = (x - cx) * cell_m, dy = (y - cy) * cell_m;
        if (dx * dx + dy * dy > radius * radius) continue;
        total += counts[size_t(y) * width + x];
        if (total >= 4) return true;
      }
    }
    return false;
  }
};

}  // namespace

void SnapRooms(const PointCloud& cloud, const BuildingLayout& layout, const SnapOptions& options,
               const std::function<void(RoomSnapshots&&)>& sink) {
  options.Check();
  cloud.CheckConsistent();
  const RoomPointIndex index(cloud, layout, options.room_margin_m, options.z_margin_m);
  const auto class_names = std::make_shared<const std::map<int32_t, std::string>>(cloud.class_names);
  const int threads = options.threads > 0 ? options.threads : DefaultThreadCount();
  for (size_t r = 0; r < layout.rooms.size(); ++r) {
    const RoomInfo& room = layout.rooms[r];
    const FloorInfo* floor = layout.FindFloor(room.floor);
    if (floor == nullptr || room.polygon.size() < 3) {
      Log(LogLevel::kWarning, "snap: room ", room.id, " has no floor ", room.floor, " or no polygon; skipped");
      continue;
    }
    RoomSnapshots snaps;
    snaps.room_id = room.id;
    snaps.floor = room.floor;
    RenderPoints points = index.Gather(room);
    double spacing = options.render.point_spacing_m;
    if (options.remove_outliers) RemoveSparsePoints(points, 0.03, spacing > 0 ? nullptr : &spacing);
    if (spacing <= 0) spacing = EstimatePointSpacing(points.positions);
    snaps.points = points.size();
    const double camera_z = 0.5 * (floor->z_floor + floor->z_ceiling);
    const HeightBand band(points, room.polygon, camera_z, options.room_margin_m);
    const double clearance = options.cameras.clearance_m;
    snaps.cameras = PlaceCameras(
        room.polygon, floor->z_floor, floor->z_ceiling, [&](const Vec2& p) { return band.Blocked(p, clearance); },
        options.cameras);
    snaps.point_spacing_m = spacing;
    snaps.views.resize(snaps.cameras.cameras.size());
    ParallelFor(snaps.views.size(), threads, [&](size_t j) {
      snaps.views[j] = RenderView(points, snaps.cameras.cameras[j], options.render, snaps.point_spacing_m);
      snaps.views[j].class_names = class_names;
    });
    snaps.positions = std::move(points.positions);
    ReportProgress(options.progress, "snap", double(r + 1) / double(layout.rooms.size()));
    sink(std::move(snaps));
  }
}

void WriteSnapshots(const std::filesystem::path& dir, const RoomSnapshots& room) {
  std::filesystem::create_directories(dir);
  for (size_t j = 0; j < room.views.size(); ++j) {
    const View& view = room.views[j];
    const std::string stem = "room" + std::to_string(room.room_id) + "_view" + std::to_string(j);
    WritePng(dir / (stem + ".png"), view.rgb);
    Image16 depth(view.width(), view.height(), 1);
    for (size_t k = 0; k < view.depth_m.size(); ++k) {
      depth.pixels[k] = uint16_t(std::clamp(std::lround(view.depth_m[k] * 1000.0), 0L, 65534L));
    }
    WritePng(dir / (stem + "_depth.png"), depth);
    if (!view.labels.empty()) {
      Image16 labels(view.width(), view.height(), 1);
      for (size_t k = 0; k < view.labels.size(); ++k) {
        labels.pixels[k] = view.labels[k] < 0 ? 65535 : uint16_t(std::min(view.labels[k], 65534));
      }
      WritePng(dir / (stem + "_labels.png"), labels);
    }
  }
}

}  // namespace openplace
