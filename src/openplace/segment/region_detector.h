#pragma once
// Room regions on a floor's maps. `RegionDetector` is the interface a learned
// detector (RoomFormer-style, on G_combine) can implement later; the
// geometric detector below needs no weights.
#include <memory>
#include <string>
#include <vector>

#include "openplace/segment/grid.h"
#include "openplace/segment/maps.h"

namespace openplace {

struct DetectedRegions {
  LabelGrid labels;            // 0 = no room, 1..n = region
  std::vector<double> scores;  // confidence in [0, 1] of region i + 1
  std::vector<std::string> notes;
  Grid<uint8_t> free_space;  // what was segmented (1 = free), for pictures; empty if the detector has none
  Grid<uint8_t> voids;       // cells read as a void (FloorVoids); empty when there is none
};

class RegionDetector {
 public:
  virtual ~RegionDetector() = default;
  virtual std::string Name() const = 0;
  virtual DetectedRegions Detect(const FloorMaps& maps) const = 0;
};

struct GeometricDetectorOptions {
  bool use_border = true;            // border cells (Eq. 2) are walls
  bool use_density = true;           // dense cells of G_den are walls
  double wall_density = 0.2;         // G_den at or above this is a wall
  bool wall_reaches_ceiling = true;  // 3D: a wall cell has structure just below the ceiling
  // 3D: a cell with structure just below the ceiling that is occupied in at
  // least this fraction of the kept slices is a wall too, where the border
  // map (3/4 of the slices) misses it because furniture hides its lower part
  // from the scanner; a door opening is empty at body height and stays open.
  // 0 turns this off.
  double partial_wall_vote = 0.25;
  bool lintels_close_doors = true;        // 3D: lintel cells count as walls, so every door with one closes
  double wall_closing_m = 0.15;           // morphological closing of the wall mask (2D maps: 0)
  double clutter_max_area_m2 = 1.5;       // free-standing compact obstacles up to this size are furniture,
  double clutter_min_half_width_m = 0.2;  // ... compact meaning at least this half-width (walls are thinner)
  double clutter_max_elongation = 2.5;    // ... or no longer than this many times its width (wall stubs are longer)
  double door_max_width_m = 2.4;          // a passage narrower than this can be a door ...
  double door_contrast_m = 0.1;           // ... when both sides are this much wider (half-widths)
  bool door_needs_lintel = false;  // 3D: ... and a lintel spans it (off: measured worse, see docs/SEGMENTATION.md)
  int lintel_min_cells = 6;        // lintel cells near the neck that confirm a door
  // A gap in a wall line is a door or an opening even where the space behind
  // is no wider than the gap (cubicles and rooms open onto a narrow corridor):
  // gaps up to this width are closed along the line of the wall (see
  // CloseWallGaps). 0 turns this off; 2D maps turn it on (SegmentOptions).
  double wall_gap_max_m = 0.0;
  double wall_gap_min_stub_m = 0.3;        // ... a wall stub beside the gap runs along its line this far
  double wall_gap_max_thickness_m = 0.35;  // ... and is no thicker than this (thicker: not a thin wall)
  double wall_gap_min_side_m = 0.3;        // ... with free space at least this deep beside it (not scan rays, noise)
  double wall_gap_open_m = 0.05;           // ... reading free structures thinner than 2x this + 1 cell as obstacle
  double min_room_area_m2 = 1.0;           // smaller regions are merged into a neighbour or dropped
  double min_floor_seen_share = 0.05;  // regions with floor points in fewer of their cells are dropped (wall hollows)
  // Free space in which nothing was seen (no floor point, nothing above it,
  // nothing under it: the storeys are open to each other there) belongs to
  // no room of this floor when it holds at least void_min_core_m2
  // of cells void_clearance_m or more from the nearest floor point: the void
  // over a double-height room, a stairwell, a light well. It leaves the
  // footprint before the rooms are found, so that rooms end at its walls as
  // at the building's outline. Far from a scanner the floor points thin out
  // but stay closer together than that. 0 turns this off.
  double void_min_core_m2 = 2.5;
  double void_clearance_m = 1.0;
  bool grow_into_walls = true;  // rooms take the wall cells up to wall_growth_m away
  double wall_growth_m = 3.0;   // (the outside competes, so exterior walls split at their middle)
  void Check() const;
};

// Distance transform, watershed from the widest points of the free space,
// then merging of basins that are not separated by a door-like neck (a
// passage narrower than a door with wider space on both sides).
class GeometricRegionDetector : public RegionDetector {
 public:
  explicit GeometricRegionDetector(GeometricDetectorOptions options = {});
  std::string Name() const override { return "geometric"; }
  DetectedRegions Detect(const FloorMaps& maps) const override;
  // The free-space mask it segments (walls removed, clutter kept), for pictures.
  Grid<uint8_t> FreeSpace(const FloorMaps& maps) const;

 private:
  GeometricDetectorOptions options_;
};

// The voids of a floor: 4-connected pieces of `free_space` where nothing was
// seen (no floor point, G_den 0, nothing under the floor: underside_seen),
// with at least min_core_m2 of cells clearance_m or more from the nearest
// floor point. An empty grid when there is none, on the lowest floor and for
// 2D maps (no underside_seen).
Grid<uint8_t> FloorVoids(const Grid<uint8_t>& free_space, const FloorMaps& maps, double min_core_m2,
                         double clearance_m);

// Exact Euclidean distance (in cells) from every cell to the nearest cell
// where mask is 0 (Felzenszwalb & Huttenlocher 2012, two 1D passes).
Grid<float> DistanceTransform(const Grid<uint8_t>& mask);

// Limits of CloseWallGaps, in cells.
struct WallGapCells {
  int max_gap = 48;       // longest run of free cells that is closed
  int min_stub = 6;       // a stub runs along the line for this many cells ...
  int max_thickness = 7;  // ... each at most this thick across (also: how near free space must be)
  int min_side = 6;       // free space beside a stub or a tip is at least this deep
  int open_radius = 1;    // free structures narrower than 2 r + 1 cells are read as obstacle
};

// Closes the gaps of wall lines in `free` (1 = free space): a run of free
// cells along a row (or a column), at most `max_gap` cells long, whose one end
// is a wall stub (obstacle cells running along the same line for `min_stub`
// cells, each at most `max_thickness` cells thick across with free space on
// both sides), and whose other end is another stub, a wall along the line with
// free space within `max_thickness` on one side only (an exterior wall), or
// the tip of a thin wall standing across the line (a partition's end). The
// free space beside a stub or a tip must be `min_side` cells deep, so that
// the slivers of unknown between the rays of a robot's scan and speckle noise
// are no walls. Returns the grid with those runs set to 0. A corridor between
// two long walls, or a wall's end facing another wall's side (a junction),
// stays open. Counts saturate at 250 cells; memory is about 6 bytes per cell.
Grid<uint8_t> CloseWallGaps(const Grid<uint8_t>& free, const WallGapCells& cells);

// Connected components (8-connected) of cells where mask != 0; returns the
// component id per cell (0 for background) and the number of components.
int ConnectedComponents(const Grid<uint8_t>& mask, LabelGrid& components);

}  // namespace openplace
