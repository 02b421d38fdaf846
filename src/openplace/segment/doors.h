#pragma once
// Doors of a scanned floor: where its lintel map (maps.h: structure above
// door height, nothing at body height) runs across a wall between two rooms,
// or between a room and the outside. A robot needs them to plan a way between
// rooms, and they say much of what a room is (a corridor opens onto many
// rooms, a bathroom onto one; docs/DETECTION.md).
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/segment/grid.h"

namespace openplace {

struct DoorDetectionOptions {
  double search_m = 0.4;     // how far from a lintel to look for the rooms it joins
  double min_width_m = 0.3;  // narrower lintels are not doors (a stray beam, a shelf top)
  double max_width_m = 3.0;  // wider ones are not doors either (a bulkhead along a room)
  // A lintel is a wall face seen from below, a line of cells; the top of a
  // wardrobe or a shelf taller than a door is a filled rectangle as deep as
  // the furniture.
  double max_thickness_m = 0.35;
  double clear_m = 0.3;    // a door's opening is free of wall cells this far to either side of its lintel
  int min_side_cells = 4;  // a room or the outside counts beside a lintel with this many cells near it
  double merge_m = 0.6;    // lintels of one pair of rooms nearer than this are one door (a wall's two faces)
  // A door to the outside has floor seen under at least this share of its
  // lintel's cells (within one cell): one walks through it. A window whose
  // wall below the sill furniture hides from the scanner is open at body
  // height too, but the wall stands on the floor there (none of it seen).
  double min_floor_under_outside = 0.2;
  // Open connections (DetectOpenConnections): two rooms within open_gap_m of
  // each other with no wall or lintel cell within open_clear_m of the line
  // between them, along at least open_min_width_m, floor seen along at least
  // open_min_floor_seen of it.
  double open_gap_m = 0.4;
  double open_clear_m = 0.15;
  double open_min_width_m = 0.6;
  double open_min_floor_seen = 0.5;
  void Check() const;
};

// One door per lintel (8-connected cells of `lintel`), open at body height on
// both sides (no cell of `wall`, the border map, within clear_m), that has two rooms of
// `rooms` beside it (room ids, 0 = none), or one room and the outside of
// `footprint` (room_b = 0) with floor seen under it (`floor_seen`,
// min_floor_under_outside; not checked when `floor_seen` is empty).
// `position` is the lintel's centre, `width` its extent along its longer
// side; lintels of the same rooms within merge_m are one door. Empty when
// `lintel` is (2D maps).
std::vector<DoorInfo> DetectDoors(const Grid<uint8_t>& lintel, const Grid<uint8_t>& wall, const LabelGrid& rooms,
                                  const Grid<uint8_t>& footprint, const Grid<uint8_t>& floor_seen, int floor,
                                  const DoorDetectionOptions& options = {});

// Open connections of a scanned floor: where two rooms of `rooms` meet (at
// most open_gap_m apart) and nothing stands between them at any height: no
// cell of `wall` (the border map) or of `lintel` near the line between them,
// and floor seen along it (`floor_seen`; not checked when empty). An open
// kitchen, a hall that opens onto the living room: what the lintel search
// cannot see, since there is no lintel. One per run of such boundary cells
// of a pair of rooms, `position` its centre, `width` its length. Empty when
// `wall` is (2D maps).
std::vector<DoorInfo> DetectOpenConnections(const Grid<uint8_t>& wall, const Grid<uint8_t>& lintel,
                                            const LabelGrid& rooms, const Grid<uint8_t>& floor_seen, int floor,
                                            const DoorDetectionOptions& options = {});

}  // namespace openplace
