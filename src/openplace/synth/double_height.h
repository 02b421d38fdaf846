#pragma once
// A double-height room for procedural plans (`synth --double-height-room`):
// one ground-floor room rising through the storey above, which has a void
// over it instead of rooms.
#include "openplace/io/layout.h"
#include "openplace/synth/floorplan.h"
#include "openplace/util/random.h"

namespace openplace::synth {

// Picks the ground floor's living room (else its largest room) among the
// rectangles and L shapes that span one side of the corridor, gives it the ceiling of the
// storey above (RoomInfo::z_ceiling) and cuts the rooms of that storey back
// to either side of it: a piece under 1.5 m^2 or narrower than 1 m is
// dropped, a room cut in two becomes two rooms of its type. The doors of the
// rooms cut are drawn again (AddConnectingDoors) and their windows over the
// void removed. Returns the room's id; 0, with the layout unchanged, when
// the building has one floor or no room fits.
int AddDoubleHeightRoom(BuildingLayout& layout, const FloorPlanOptions& plan, Rng& rng);

}  // namespace openplace::synth
