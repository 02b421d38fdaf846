#pragma once
// Splitting a building cloud into floors from the height distribution of its
// horizontal surfaces.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "openplace/io/point_cloud.h"

namespace openplace {

struct FloorSplitOptions {
  double bin_m = 0.05;       // height histogram bin
  double area_cell_m = 0.2;  // xy cell for "area covered at this height"
  double min_storey_m =
      2.2;  // floor-to-ceiling height range of a storey (a ceiling sits above door tops and 2 m wardrobes)
  double max_storey_m = 5.0;
  double max_slab_m = 1.2;     // ceiling of one floor to the floor above
  double peak_fraction = 0.2;  // a horizontal surface covers this share of the largest one
  bool level = true;           // correct a tilt of a few degrees first
  double max_tilt_deg = 10.0;
  uint64_t seed = 1;
  void Check() const;
};

struct FloorBand {
  int index = 0;
  double z_floor = 0;           // height of the floor surface
  double z_ceiling = 0;         // height of the ceiling (or of the highest points when there is none)
  double z_min = 0, z_max = 0;  // the band of points that belongs to this floor
  bool ceiling_found = true;
};

struct FloorSplit {
  std::vector<FloorBand> floors;
  // Rotation applied to level the cloud (identity when not tilted): points
  // in the leveled frame are leveled_from_input * p.
  Eigen::Matrix3d leveled_from_input = Eigen::Matrix3d::Identity();
  double tilt_deg = 0;
  std::vector<std::string> notes;  // what was assumed ("no floors found: one floor")
};

// Throws Error for an empty cloud. When no storey structure is found the
// cloud is one floor, and a note says so.
FloorSplit SplitFloors(const PointCloud& cloud, const FloorSplitOptions& options);

// Rotates the cloud's positions in place.
void ApplyRotation(PointCloud& cloud, const Eigen::Matrix3d& rotation);

}  // namespace openplace
