#include "openplace/snap/render.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "openplace/util/error.h"

namespace openplace {

void RenderOptions::Check() const {
  Require(point_spacing_m >= 0 && point_spacing_m < 1, "snap: point spacing must be in [0, 1) m");
  Require(splat_scale > 0 && splat_scale <= 10, "snap: splat scale must be in (0, 10]");
  Require(max_splat_px >= 1 && max_splat_px <= 64, "snap: max splat size must be in [1, 64] pixels");
  Require(near_m > 0 && near_m < 1, "snap: near plane must be in (0, 1) m");
}

namespace {

constexpr float kVoxel = 0.1f;

// Points per 0.1 m voxel on a dense grid over the points' bounds (a hash map
// was a third of the snapping time), with the voxel of every point.
struct VoxelCounts {
  std::vector<uint32_t> counts;    // per voxel
  std::vector<uint32_t> voxel_of;  // per point
  uint32_t median_occupied = 0;

  explicit VoxelCounts(const std::vector<Eigen::Vector3f>& positions) {
    Eigen::Vector3f lo = positions.front(), hi = positions.front();
    for (const auto& p : positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3f extent = (hi - lo) / kVoxel;
    // Clamp the grid: points beyond 1024 voxels (100 m) along an axis share the last layer.
    const int nx = std::min(1024, int(extent.x()) + 1), ny = std::min(1024, int(extent.y()) + 1),
              nz = std::min(1024, int(extent.z()) + 1);
    counts.assign(size_t(nx) * ny * nz, 0);
    voxel_of.resize(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
      const Eigen::Vector3f q = (positions[i] - lo) / kVoxel;
      const int x = std::min(nx - 1, int(q.x())), y = std::min(ny - 1, int(q.y())), z = std::min(nz - 1, int(q.z()));
      voxel_of[i] = uint32_t((size_t(z) * ny + y) * nx + x);
      ++counts[voxel_of[i]];
    }
    std::vector<uint32_t> occupied;
    for (const uint32_t c : counts) {
      if (c > 0) occupied.push_back(c);
    }
    std::nth_element(occupied.begin(), occupied.begin() + occupied.size() / 2, occupied.end());
    median_occupied = occupied[occupied.size() / 2];
  }
};

}  // namespace

static double SpacingFromCount(uint32_t median_occupied) {
  return std::clamp(kVoxel / std::sqrt(std::max(1.0, double(median_occupied))), 0.002, 0.1);
}

size_t RemoveSparsePoints(RenderPoints& points, double fraction, double* spacing_m) {
  if (points.size() == 0) {
    if (spacing_m) *spacing_m = 0.02;
    return 0;
  }
  const VoxelCounts voxels(points.positions);
  if (spacing_m) *spacing_m = SpacingFromCount(voxels.median_occupied);
  const double threshold = std::max(2.0, fraction * voxels.median_occupied);
  size_t kept = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (voxels.counts[voxels.voxel_of[i]] < threshold) continue;
    points.positions[kept] = points.positions[i];
    if (!points.colors.empty()) points.colors[kept] = points.colors[i];
    if (!points.labels.empty()) points.labels[kept] = points.labels[i];
    ++kept;
  }
  const size_t dropped = points.size() - kept;
  points.positions.resize(kept);
  if (!points.colors.empty()) points.colors.resize(kept);
  if (!points.labels.empty()) points.labels.resize(kept);
  return dropped;
}

double EstimatePointSpacing(const std::vector<Eigen::Vector3f>& positions) {
  if (positions.empty()) return 0.02;
  // Median occupied-voxel count (robust to a few very dense voxels).
  return SpacingFromCount(VoxelCounts(positions).median_occupied);
}

View RenderView(const RenderPoints& points, const CameraPose& camera, const RenderOptions& options,
                double point_spacing_m) {
  const int w = camera.width, h = camera.height;
  View view;
  view.camera = camera;
  view.rgb = Image8(w, h, 3);
  view.depth_m.assign(size_t(w) * h, 0.0f);
  const bool has_labels = !points.labels.empty();
  const bool has_colors = !points.colors.empty();
  // Camera frame: x right, y down, z forward.
  const Eigen::Vector3f forward = camera.forward.cast<float>().normalized();
  Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ());
  if (right.norm() < 1e-6f) right = Eigen::Vector3f::UnitX();
  right.normalize();
  const Eigen::Vector3f down = forward.cross(right);
  const Eigen::Vector3f origin = camera.position.cast<float>();
  const float focal = float(0.5 * w / std::tan(0.5 * camera.fov_deg * M_PI / 180.0));
  const float cx = 0.5f * w, cy = 0.5f * h;
  const float splat_world = float(options.splat_scale * point_spacing_m);
  const float near = float(options.near_m);
  const float max_half = 0.5f * float(options.max_splat_px);

  // The z-buffer keeps the depth and the index of the winning point; colours
  // and labels are looked up once per pixel at the end, so the inner loop
  // touches only two arrays.
  std::vector<float> zbuffer(size_t(w) * h, std::numeric_limits<float>::infinity());
  std::vector<uint32_t> winner(size_t(w) * h, UINT32_MAX);
  // Row i of the rotation projects onto the camera axes.
  const float r0 = right.x(), r1 = right.y(), r2 = right.z();
  const float d0 = down.x(), d1 = down.y(), d2 = down.z();
  const float f0 = forward.x(), f1 = forward.y(), f2 = forward.z();
  const float ox = origin.x(), oy = origin.y(), oz = origin.z();
  const size_t n = points.size();
  const Eigen::Vector3f* pos = points.positions.data();
  for (size_t i = 0; i < n; ++i) {
    const float px = pos[i].x() - ox, py = pos[i].y() - oy, pz = pos[i].z() - oz;
    const float z = f0 * px + f1 * py + f2 * pz;
    if (z < near) continue;
    const float inv_z = 1.0f / z;
    const float u = cx + focal * (r0 * px + r1 * py + r2 * pz) * inv_z;
    const float v = cy + focal * (d0 * px + d1 * py + d2 * pz) * inv_z;
    const float half = std::min(max_half, 0.5f * focal * splat_world * inv_z);
    // Cull before converting to int (far off-screen values overflow).
    if (u + half < 0 || v + half < 0 || u - half >= float(w) || v - half >= float(h)) continue;
    const int x0 = std::max(0, int(u - half)), x1 = std::min(w - 1, int(u + half));
    const int y0 = std::max(0, int(v - half)), y1 = std::min(h - 1, int(v + half));
    for (int y = y0; y <= y1; ++y) {
      float* zrow = zbuffer.data() + size_t(y) * w;
      uint32_t* wrow = winner.data() + size_t(y) * w;
      for (int x = x0; x <= x1; ++x) {
        if (z < zrow[x]) {
          zrow[x] = z;
          wrow[x] = uint32_t(i);
        }
      }
    }
  }

  if (has_labels) view.labels.assign(size_t(w) * h, -1);
  float zmin = 1e30f, zmax = -1e30f;
  if (!has_colors) {
    for (const auto& p : points.positions) {
      zmin = std::min(zmin, p.z());
      zmax = std::max(zmax, p.z());
    }
  }
  for (size_t k = 0; k < size_t(w) * h; ++k) {
    uint8_t* rgb = view.rgb.pixels.data() + 3 * k;
    const uint32_t i = winner[k];
    if (i == UINT32_MAX) {
      rgb[0] = options.background.r;
      rgb[1] = options.background.g;
      rgb[2] = options.background.b;
      continue;
    }
    view.depth_m[k] = zbuffer[k];
    if (has_labels) view.labels[k] = points.labels[i];
    if (has_colors) {
      rgb[0] = points.colors[i].r;
      rgb[1] = points.colors[i].g;
      rgb[2] = points.colors[i].b;
    } else {
      const float t = zmax > zmin ? (points.positions[i].z() - zmin) / (zmax - zmin) : 0.5f;
      const auto grey = uint8_t(60 + 170 * t);
      rgb[0] = rgb[1] = rgb[2] = grey;
    }
  }
  return view;
}

}  // namespace openplace
