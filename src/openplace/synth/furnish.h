#pragma once
// Furniture placement by room type: objects against walls or free-standing,
// in groups (chairs around a table, a chair at a desk, a tv on its stand),
// inside the room, never overlapping each other, never in front of a door or
// across an open-plan opening, tall objects not in front of windows.
#include "openplace/io/layout.h"
#include "openplace/util/random.h"

namespace openplace::synth {

struct FurnishOptions {
  double wall_half_thickness_m = 0.15;  // objects stand this far from wall centre lines
  double door_clearance_m = 0.9;        // depth kept free on each side of a door
  int attempts_per_object = 60;         // placement tries before an object is skipped
  void Check() const;
};

// Appends objects for every room that has none yet (ids continue after the
// largest existing id). Deterministic in rng.
void FurnishRooms(BuildingLayout& layout, const FurnishOptions& options, Rng& rng);

}  // namespace openplace::synth
