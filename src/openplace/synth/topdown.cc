#include "openplace/synth/topdown.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "openplace/synth/catalogue.h"
#include "openplace/util/error.h"

namespace openplace::synth {

Rgb8 ClassColor(int32_t label) {
  switch (label) {
    case kClassUnknown:
      return {220, 30, 30};
    case kClassWall:
      return {20, 20, 20};
    case kClassFloor:
      return {215, 215, 210};
    case kClassCeiling:
      return {250, 250, 250};
    case kClassDoorFrame:
      return {140, 90, 40};
    case kClassWindow:
      return {60, 170, 230};
    default:
      break;
  }
  return DistinctColor(label, 40, 180);  // objects
}

Image8 RenderTopDown(const PointCloud& cloud, const BuildingLayout& truth, int floor_index, double cell_m) {
  const FloorInfo* floor = truth.FindFloor(floor_index);
  Require(floor != nullptr, "no floor " + std::to_string(floor_index));
  Require(cloud.has_labels(), "top-down render needs labelled points");
  Box2 box{Vec2(1e300, 1e300), Vec2(-1e300, -1e300)};
  for (const RoomInfo& r : truth.rooms) {
    if (r.floor != floor_index) continue;
    const Box2 b = Bounds(r.polygon);
    box.min = box.min.cwiseMin(b.min);
    box.max = box.max.cwiseMax(b.max);
  }
  Require(box.max.x() > box.min.x(), "floor has no rooms");
  box.min.array() -= 0.5;
  box.max.array() += 0.5;
  const int w = static_cast<int>(std::ceil(box.Width() / cell_m)),
            h = static_cast<int>(std::ceil(box.Height() / cell_m));
  Require(int64_t(w) * h < 100'000'000, "top-down image too large");
  Image8 image(w, h, 3, 255);
  std::vector<float> top(size_t(w) * h, -std::numeric_limits<float>::infinity());
  std::vector<int32_t> label(size_t(w) * h, -1);
  const float z_lo = static_cast<float>(floor->z_floor - 0.2), z_hi = static_cast<float>(floor->z_ceiling - 0.05);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.positions[i];
    if (p.z() < z_lo || p.z() > z_hi || cloud.labels[i] == kClassCeiling) continue;
    const int x = static_cast<int>((p.x() - box.min.x()) / cell_m);
    const int y = h - 1 - static_cast<int>((p.y() - box.min.y()) / cell_m);  // row 0 at max y
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    const size_t c = size_t(y) * w + x;
    if (p.z() > top[c]) {
      top[c] = p.z();
      label[c] = cloud.labels[i];
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int32_t l = label[size_t(y) * w + x];
      if (l < 0) continue;
      const Rgb8 c = ClassColor(l);
      image.at(x, y, 0) = c.r;
      image.at(x, y, 1) = c.g;
      image.at(x, y, 2) = c.b;
    }
  }
  // Room outlines in blue.
  for (const RoomInfo& r : truth.rooms) {
    if (r.floor != floor_index) continue;
    for (size_t k = 0; k < r.polygon.size(); ++k) {
      const Vec2 a = r.polygon[k], b = r.polygon[(k + 1) % r.polygon.size()];
      const int steps = std::max(1, static_cast<int>((b - a).norm() / (cell_m * 0.5)));
      for (int s = 0; s <= steps; ++s) {
        const Vec2 p = a + (b - a) * (static_cast<double>(s) / steps);
        const int x = static_cast<int>((p.x() - box.min.x()) / cell_m);
        const int y = h - 1 - static_cast<int>((p.y() - box.min.y()) / cell_m);
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        image.at(x, y, 0) = 30;
        image.at(x, y, 1) = 60;
        image.at(x, y, 2) = 255;
      }
    }
  }
  return image;
}

}  // namespace openplace::synth
