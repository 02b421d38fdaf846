#pragma once
// Doors and windows of a CubiCasa plan from its line drawing. The shared
// CubiCasa rasters (docs/PLANS.md) give room classes but draw door openings
// as wall; beside each `annotation/<id>.png` an `img_partition/<id>.png`
// draws the same plan's walls (red outlines), doors (blue rectangles) and
// windows (black rectangles), resized to fit a 512 x 512 canvas and centred.
// This maps that drawing back onto the room raster and finds, per door, the
// rooms on either side, and per window, the room it lights.
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/io/png.h"
#include "openplace/segment/grid.h"

namespace openplace {

// Drawing pixel = offset + scale * raster pixel (both with row 0 at the top).
struct PartitionFrame {
  double scale = 1;
  double offset_x = 0, offset_y = 0;
};
// The fit-and-centre frame of a raster_width x raster_height plan on a
// drawing of drawing_width x drawing_height pixels.
PartitionFrame FitPartitionFrame(int raster_width, int raster_height, int drawing_width, int drawing_height);

struct PartitionOpeningsOptions {
  double probe_m = 0.6;                // how far beyond an opening's wall line to look for the rooms it joins
  double min_door_m = 0.5;             // shorter blue marks are not doors (hinge ticks, drawing noise)
  double min_window_m = 0.4;           // shorter black marks are not windows (wall junction dots)
  double min_window_elongation = 2.5;  // a window is a long thin rectangle; junction dots are square
  double merge_m = 0.3;                // doors of one pair of rooms closer than this are one door
  void Check() const;
};

struct PartitionOpenings {
  std::vector<DoorInfo> doors;  // floor 0; room_b = 0 for a door to the outside
  std::vector<WindowInfo> windows;
  // The share of the drawing's wall pixels that land on (or within two
  // drawing pixels of) a wall of the raster: how well the two agree. A
  // drawing of another plan or another crop scores far lower.
  double wall_agreement = 0;
  int unmatched_doors = 0;  // blue marks with no room on either side, or one room on both
};

// `drawing`: the RGB drawing; `classes`: the CubiCasa class raster (2 =
// wall); `rooms`: the imported room ids per cell in the world frame of the
// import, where raster pixel (px, py) covers x in [px, px + 1) * m_per_px
// and y in [height - 1 - py, height - py) * m_per_px.
PartitionOpenings ReadPartitionOpenings(const Image8& drawing, const Image8& classes, double m_per_px,
                                        const LabelGrid& rooms, const PartitionOpeningsOptions& options = {});

}  // namespace openplace
