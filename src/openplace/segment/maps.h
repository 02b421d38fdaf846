#pragma once
#include <cstdint>
// The paper's "BorderFormer" front end: per floor, a density map, a border
// map from horizontal slices, and their combination (Eq. 1-3). See
// docs/SEGMENTATION.md for how the equations are read.
#include <string>
#include <vector>

#include "openplace/io/point_cloud.h"
#include "openplace/segment/floors.h"
#include "openplace/segment/grid.h"

namespace openplace {

struct MapOptions {
  double cell_m = 0.05;                // grid cell size
  double margin_m = 0.5;               // grid border around the floor's points
  int64_t max_cells_per_side = 20000;  // a larger grid is an error, not an allocation
  double band_clearance_m = 0.1;       // density and slices skip this much above the floor and below the ceiling
  double density_percentile = 0.98;    // G_den = min(1, count / this percentile of non-empty cells)
  int slices = 24;                     // N horizontal slices between floor and ceiling
  double delta_b = 15.0;               // keep slices with S / delta_b < S_k ...
  double delta_t = 5.0;                // ... < S / delta_t
  double border_vote = 0.75;           // a border cell is occupied in at least this share of kept slices
  // Footprint, floor and slice occupancy come from the points thinned to
  // about this many points per m^2 of wall (estimated per floor, see
  // WallPointDensity), so that they do not depend on the scan's density;
  // sparser scans are used whole. 0 uses every point.
  double occupancy_points_per_m2 = 1000.0;
  int slice_dilation_cells = 1;                // occupancy of a slice counts this many cells around (sparse scans)
  double gamma = 0.9;                          // Eq. (3): G_combine = gamma * G_den + (1 - gamma) * G_border
  double door_top_m = 2.1;                     // lintel map: occupied above this height over the floor ...
  double body_low_m = 0.3, body_high_m = 1.9;  // ... and free between these
  double ceiling_band_m = 0.35;                // near_ceiling map: slices this close below the ceiling
  // Gaps in the footprint with no point at all (not even ceiling) are filled
  // up to this area; larger ones are not building (a courtyard, a light well).
  double footprint_max_hole_m2 = 4.0;
  void Check() const;
};

// How far below a floor's surface its underside is looked for: the slab and
// the ceiling of the storey below.
inline constexpr double kUndersideDepthM = 1.0;

struct FloorMaps {
  int floor_index = 0;
  GridSpec spec;
  Grid<float> density;       // G_den in [0, 1]
  Grid<uint8_t> border;      // G_border in {0, 1}
  Grid<float> combined;      // G_combine in [0, 1]
  Grid<uint8_t> footprint;   // 1 inside the floor (any point of the floor above it, holes filled)
  Grid<uint8_t> floor_seen;  // 1 where floor points were observed
  // 1 where points lie up to kUndersideDepthM below this floor's surface (the
  // ceiling of the storey below, seen from under it). Empty on the lowest
  // floor and for 2D maps. Where neither this nor the floor was seen, the
  // storeys are open to each other: a void (region_detector.h, FloorVoids).
  Grid<uint8_t> underside_seen;
  // 1 where there is structure above door height but nothing at body
  // height: the lintel over a door opening. Empty for 2D maps.
  Grid<uint8_t> lintel;
  // 1 where something is within ceiling_band_m below the ceiling: walls reach
  // it, furniture does not. Empty for 2D maps.
  Grid<uint8_t> near_ceiling;
  // How many of the kept slices are occupied at the cell (the votes of Eq. 2
  // before its threshold). Empty for 2D maps.
  Grid<uint8_t> kept_votes;
  // 2D maps: cells the map marks unknown (counted as occupied by the maps
  // above, drawn apart in pictures). Empty for point clouds.
  Grid<uint8_t> unknown;
  int slices_kept = 0;
  // When no slice had S / delta_b < S_k < S / delta_t: how many slices nearest
  // to that range were kept instead (0 when Eq. 1 kept some).
  int slices_nearest_kept = 0;
  double wall_points_per_m2 = 0;  // the floor's estimated density on walls
  double occupancy_keep = 1;      // share of the points the occupancy maps used
  double footprint_area_m2 = 0;
  std::vector<double> slice_area_m2;  // S_k of every slice
  std::vector<bool> slice_kept;
};

// Points of `cloud` with z in the band of `floor` (leveled frame).
FloorMaps ComputeFloorMaps(const PointCloud& cloud, const FloorBand& floor, const MapOptions& options);

// Helpers shared with the 2D-map path and the detector.
// 0-regions enclosed by 1s (4-connected, not reaching the grid's edge) become
// 1, those of at most max_hole_cells cells only when given.
Grid<uint8_t> FillHoles(const Grid<uint8_t>& mask, size_t max_hole_cells = SIZE_MAX);
Grid<uint8_t> Dilate(const Grid<uint8_t>& mask, int radius_cells);
// Points per m^2 of vertical surface from the per-cell counts of a band of
// the given height: the point-weighted median count over the cell's side
// times the height. Scanner-agnostic: measured on the scan itself.
double WallPointDensity(const Grid<uint32_t>& band_counts, double band_height_m);
Grid<uint8_t> Erode(const Grid<uint8_t>& mask, int radius_cells);

}  // namespace openplace
