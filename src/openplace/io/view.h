#pragma once
// One rendered snapshot of a room: what the Snap stage produces and what an
// Encoder consumes. Row 0 of every image is the top of the picture.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "openplace/io/png.h"

namespace openplace {

// A pinhole camera at `position` (world frame, metres) looking along
// `forward` (horizontal for Snap's cameras), z up.
struct CameraPose {
  Eigen::Vector3d position{0, 0, 0};
  Eigen::Vector3d forward{1, 0, 0};  // unit
  double fov_deg = 90;               // horizontal field of view
  int width = 336, height = 336;
  bool moved = false;  // moved inward from its place on the ellipse
};

struct View {
  CameraPose camera;
  Image8 rgb;                   // 3 channels, background where no point landed
  std::vector<float> depth_m;   // per pixel, 0 = no point
  std::vector<int32_t> labels;  // per pixel class id, -1 = no point; empty when the cloud has no labels
  std::shared_ptr<const std::map<int32_t, std::string>> class_names;  // label id -> name (may be null)
  int width() const { return rgb.width; }
  int height() const { return rgb.height; }
};

}  // namespace openplace
