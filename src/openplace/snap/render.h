#pragma once
// Perspective z-buffer point splatting on the CPU.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "openplace/io/point_cloud.h"
#include "openplace/io/view.h"

namespace openplace {

// The points one room's views are rendered from (a copy gathered once, so the
// renderer streams contiguous arrays).
struct RenderPoints {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Rgb8> colors;     // empty: shaded grey by height
  std::vector<int32_t> labels;  // empty: views carry no label image
  size_t size() const { return positions.size(); }
};

struct RenderOptions {
  double point_spacing_m = 0;  // typical distance between neighbouring points; 0 = estimate from the points
  double splat_scale =
      2.2;  // a splat covers splat_scale * spacing on the surface (random samples need > 1 to close holes)
  int max_splat_px = 15;           // cap on the splat side near the camera
  double near_m = 0.05;            // points closer than this along the view axis are dropped
  Rgb8 background{128, 128, 128};  // neutral grey where no point lands
  void Check() const;
};

// Drops isolated points (scanner outliers, which would otherwise show as
// big squares near a camera): points in 0.1 m voxels holding fewer than
// max(2, fraction * median occupied-voxel count) points. Returns the number dropped.
// When `spacing_m` is given it receives EstimatePointSpacing of the input
// (both come from the same voxel counts).
size_t RemoveSparsePoints(RenderPoints& points, double fraction = 0.03, double* spacing_m = nullptr);

// Surface point spacing from the occupancy of 0.1 m voxels: a voxel that a
// surface crosses holds about (0.1 / spacing)^2 points.
double EstimatePointSpacing(const std::vector<Eigen::Vector3f>& positions);

// Renders one view. Each point covers a square of side
// max(1, f * splat_scale * spacing / depth) pixels (depth-adaptive: near
// points grow, far ones shrink), nearest depth wins.
View RenderView(const RenderPoints& points, const CameraPose& camera, const RenderOptions& options,
                double point_spacing_m);

}  // namespace openplace
