#include "openplace/snap/cameras.h"

#include <cmath>

#include "openplace/util/error.h"

namespace openplace {

void CameraPlacementOptions::Check() const {
  Require(views >= 1 && views <= 360, "snap: views must be in [1, 360]");
  Require(fov_deg > 1 && fov_deg < 179, "snap: field of view must be in (1, 179) degrees");
  Require(width >= 8 && height >= 8 && width <= 8192 && height <= 8192, "snap: image size must be in [8, 8192]");
  Require(clearance_m >= 0 && clearance_m < 5, "snap: clearance must be in [0, 5) m");
  Require(shrink_step > 0 && shrink_step <= 1, "snap: shrink step must be in (0, 1]");
}

namespace {

// The interior point farthest from the outline, searched on a grid: the
// centre of rooms whose box centre lies outside them (L shapes).
Vec2 DeepestPoint(const Polygon2& room) {
  const Box2 bounds = Bounds(room);
  const int n = 40;
  Vec2 best = Centroid(room);
  double best_distance = PointInPolygon(room, best) ? DistanceToBoundary(room, best) : -1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Vec2 p(bounds.min.x() + (i + 0.5) / n * bounds.Width(), bounds.min.y() + (j + 0.5) / n * bounds.Height());
      if (!PointInPolygon(room, p)) continue;
      const double d = DistanceToBoundary(room, p);
      if (d > best_distance) {
        best_distance = d;
        best = p;
      }
    }
  }
  return best;
}

}  // namespace

RoomCameras PlaceCameras(const Polygon2& room, double z_floor, double z_ceiling,
                         const std::function<bool(const Vec2&)>& blocked, const CameraPlacementOptions& options) {
  options.Check();
  Require(room.size() >= 3, "snap: a room polygon needs at least 3 vertices");
  RoomCameras result;
  result.box = MinAreaRect(room);
  result.camera_z = 0.5 * (z_floor + z_ceiling);
  const auto free = [&](const Vec2& p) {
    return PointInPolygon(room, p) && DistanceToBoundary(room, p) >= options.clearance_m && !(blocked && blocked(p));
  };
  result.center = result.box.center;
  if (!PointInPolygon(room, result.center)) result.center = DeepestPoint(room);

  const Vec2 u(std::cos(result.box.yaw), std::sin(result.box.yaw));
  const Vec2 v(-u.y(), u.x());
  for (int j = 0; j < options.views; ++j) {
    const double theta = 2 * M_PI * j / options.views;
    // Eq. (4): a point of the ellipse inscribed in the box.
    const Vec2 on_ellipse = result.box.center + result.box.half_size.x() * std::cos(theta) * u +
                            result.box.half_size.y() * std::sin(theta) * v;
    Vec2 position = on_ellipse;
    bool moved = false;
    bool placed = free(position);
    // Move inward along the ray to the centre until the camera is free.
    for (double t = 1 - options.shrink_step; !placed && t > 1e-9; t -= options.shrink_step) {
      position = result.center + t * (on_ellipse - result.center);
      moved = true;
      placed = free(position);
    }
    if (!placed) {
      position = result.center;
      ++result.at_center;
    }
    CameraPose pose;
    pose.position = {position.x(), position.y(), result.camera_z};
    Vec2 look = result.center - position;
    if (look.norm() < 1e-6) look = -(on_ellipse - result.center);  // at the centre: keep the ellipse direction
    if (look.norm() < 1e-6) look = Vec2(std::cos(theta), std::sin(theta));
    look.normalize();
    pose.forward = {look.x(), look.y(), 0};
    pose.fov_deg = options.fov_deg;
    pose.width = options.width;
    pose.height = options.height;
    pose.moved = moved;
    result.moved += moved ? 1 : 0;
    result.cameras.push_back(pose);
  }
  return result;
}

}  // namespace openplace
