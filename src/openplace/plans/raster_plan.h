#pragma once
// Real floor plans as layouts: the shared raster core of the importers. A
// plan is rasterised into room regions, wall cells and the outside; rooms
// then grow into the walls between them (each wall cell to the nearest room)
// so that their polygons meet at wall centre lines, as the layout schema and
// `synth --layout` expect (docs/FORMATS.md).
#include <map>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/segment/grid.h"

namespace openplace {

struct RasterPlan {
  GridSpec spec;                                  // cell size in metres; row 0 is the lowest y
  LabelGrid regions;                              // room region id per cell, 0 = not a room
  Grid<uint8_t> wall;                             // 1 = wall cell (rooms may grow into it)
  std::map<int, std::vector<std::string>> types;  // region id -> room types (may be empty)
};

struct RasterPlanOptions {
  double min_room_area_m2 = 1.0;     // smaller regions become wall
  double wall_growth_m = 0.4;        // how far a room may grow into wall cells (half the thickest wall)
  double split_around_min_m2 = 4.0;  // a room around enclosed rooms of at least this area is split; smaller ones (a
                                     // walled-in closet) merge into it
  double polygon_tolerance_m =
      0;  // exact cell outlines (collinear vertices dropped): simplifying could make neighbours overlap
  // Rooms that meet with no wall between them (a change of room class is the
  // only boundary, as CubiCasa's open kitchens and halls) are joined by open
  // connections, one per run of at least min_open_boundary_m.
  bool open_boundaries = false;
  double min_open_boundary_m = 0.5;
  void Check() const;
};

struct RasterPlanResult {
  BuildingLayout layout;    // one floor (index 0), rooms with polygons and types
  LabelGrid rooms;          // final room ids per cell (after growth)
  int dropped_small = 0;    // regions under the minimum area
  int merged_enclosed = 0;  // regions inside another room's outline, merged into it (when it cannot be split)
  int split_around = 0;  // rooms that surrounded others (a corridor ring), split in pieces joined by open connections
  int open_boundaries = 0;  // open connections where rooms meet without a wall (options.open_boundaries)
};

RasterPlanResult LayoutFromRaster(const RasterPlan& plan, const RasterPlanOptions& options = {});

// 4-connected components of cells whose `key` is equal and non-zero: one
// region per connected run of one class (CubiCasa room classes, R2V free space).
LabelGrid ComponentsByKey(const Grid<int32_t>& key, int* count = nullptr);

// The room id at a world point of a room grid (0 outside the grid or a room).
int RoomAt(const LabelGrid& rooms, const Vec2& p);

}  // namespace openplace
