#pragma once
// The room-type vocabulary shared by the instruction bank, the synthetic
// generator's truth.json, the room-shape prior and building maps.
#include <string>
#include <vector>

namespace openplace {

// The nine room types, lower case, in a fixed order: bedroom, bathroom,
// kitchen, dining room, living room, office, corridor, laundry room, closet.
const std::vector<std::string>& RoomTypes();

}  // namespace openplace
