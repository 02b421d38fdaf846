#pragma once
// Procedural rectilinear floor plans: a corridor spine with rooms on both
// sides, some rooms L-shaped around a small back room, some kitchens open to
// the dining room, every room reachable through doors.
#include <cstdint>

#include "openplace/io/layout.h"
#include "openplace/util/random.h"

namespace openplace::synth {

struct FloorPlanOptions {
  int floors = 1;                  // 1 to 4
  int rooms_per_floor = 8;         // 4 to 30 (a corridor counts as a room)
  double min_wall_height_m = 2.4;  // storey wall height drawn in this range
  double max_wall_height_m = 3.2;
  double slab_thickness_m = 0.3;       // between the ceiling of one floor and the next floor
  double open_plan_probability = 0.5;  // kitchen and dining room without a wall between them
  double l_shape_probability = 0.6;    // a small back room cut out of a big room's corner
  double door_min_width_m = 0.8;
  double door_max_width_m = 1.0;
  double door_height_m = 2.05;
  void Check() const;
};

// Rooms, doors and windows of a building (no objects); deterministic in rng.
BuildingLayout GenerateFloorPlan(const FloorPlanOptions& options, Rng& rng);

// Doors so that every room on each floor is reachable: a breadth-first tree
// over rooms that share at least min_shared_m of wall, rooted at the corridor
// (else the largest room); open-plan connections count as links. Throws
// Error when some room cannot be reached.
void AddConnectingDoors(BuildingLayout& layout, const FloorPlanOptions& options, Rng& rng, double min_shared_m = 1.3);

// Windows on exterior walls of rooms with an outside wall (not corridors or
// closets); bathrooms get small high windows.
void AddWindows(BuildingLayout& layout, Rng& rng);

}  // namespace openplace::synth
