#include "openplace/io/room_types.h"

namespace openplace {

const std::vector<std::string>& RoomTypes() {
  static const std::vector<std::string> types = {"bedroom", "bathroom", "kitchen",      "dining room", "living room",
                                                 "office",  "corridor", "laundry room", "closet"};
  return types;
}

}  // namespace openplace
