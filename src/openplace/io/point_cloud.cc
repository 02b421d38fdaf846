#include "openplace/io/point_cloud.h"

#include "openplace/util/error.h"

namespace openplace {

void PointCloud::CheckConsistent() const {
  const size_t n = positions.size();
  Require(colors.empty() || colors.size() == n, "point cloud: colour count differs from point count");
  Require(labels.empty() || labels.size() == n, "point cloud: label count differs from point count");
  Require(instances.empty() || instances.size() == n, "point cloud: instance count differs from point count");
}

namespace {
template <typename T>
void FilterVector(std::vector<T>& values, const std::vector<bool>& keep) {
  if (values.empty()) return;
  size_t out = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (keep[i]) values[out++] = values[i];
  }
  values.resize(out);
  values.shrink_to_fit();
}
template <typename T>
void AppendVector(std::vector<T>& to, const std::vector<T>& from, size_t old_size, size_t added) {
  if (to.empty() && from.empty()) return;
  Require(to.size() == old_size && from.size() == added, "point cloud: cannot append clouds with different attributes");
  to.insert(to.end(), from.begin(), from.end());
}
}  // namespace

void PointCloud::Filter(const std::vector<bool>& keep) {
  Require(keep.size() == positions.size(), "point cloud: filter mask has the wrong length");
  FilterVector(positions, keep);
  FilterVector(colors, keep);
  FilterVector(labels, keep);
  FilterVector(instances, keep);
}

void PointCloud::Append(const PointCloud& other) {
  const size_t old_size = size();
  if (old_size == 0) {
    *this = other;
    return;
  }
  AppendVector(colors, other.colors, old_size, other.size());
  AppendVector(labels, other.labels, old_size, other.size());
  AppendVector(instances, other.instances, old_size, other.size());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  if (other.offset != offset) {
    // Into this cloud's frame (in double: the offsets can be large).
    const Eigen::Vector3d shift = other.offset - offset;
    for (size_t i = old_size; i < positions.size(); ++i) {
      positions[i] = (positions[i].cast<double>() + shift).cast<float>();
    }
  }
  for (const auto& [id, name] : other.class_names) class_names.emplace(id, name);
}

size_t PointCloud::MemoryBytes() const {
  return positions.size() * sizeof(Eigen::Vector3f) + colors.size() * sizeof(Rgb8) + labels.size() * sizeof(int32_t) +
         instances.size() * sizeof(int32_t);
}

Bounds3 ComputeBounds(const PointCloud& cloud) {
  Bounds3 bounds;
  if (cloud.empty()) return bounds;
  bounds.min = bounds.max = cloud.positions[0];
  for (const Eigen::Vector3f& p : cloud.positions) {
    bounds.min = bounds.min.cwiseMin(p);
    bounds.max = bounds.max.cwiseMax(p);
  }
  return bounds;
}

}  // namespace openplace
