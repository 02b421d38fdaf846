#pragma once
// The point cloud that every stage passes around: structure of arrays, one
// entry per point, optional attributes empty when absent. Units are metres,
// the world frame is z up.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace openplace {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};

struct PointCloud {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Rgb8> colors;                    // empty or one per point
  std::vector<int32_t> labels;                 // semantic class id per point, empty or one per point
  std::vector<int32_t> instances;              // instance id per point, empty or one per point
  std::map<int32_t, std::string> class_names;  // label id -> class name
  // The file's coordinates are positions + offset (input units and frame):
  // a scan far from the origin is re-centred while it is read, in double,
  // so that float positions keep their precision (ReadOptions::recenter_beyond).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();

  size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_labels() const { return !labels.empty(); }
  bool has_instances() const { return !instances.empty(); }
  // Throws Error when an attribute array has the wrong length.
  void CheckConsistent() const;
  // Keeps the points whose flag is true, in order, in every attribute.
  void Filter(const std::vector<bool>& keep);
  // Appends `other` (attributes must be present in both or neither), moved
  // into this cloud's offset.
  void Append(const PointCloud& other);
  // Bytes held by the arrays (what "the points' size in memory" means).
  size_t MemoryBytes() const;
};

struct Bounds3 {
  Eigen::Vector3f min{0, 0, 0};
  Eigen::Vector3f max{0, 0, 0};
};
// Axis-aligned bounds of the positions (zeros for an empty cloud).
Bounds3 ComputeBounds(const PointCloud& cloud);

}  // namespace openplace
