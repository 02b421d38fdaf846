// Fuzz target: a ROS map_server map: map.yaml, then (after a ===== line) the image it names (map.pgm or map.png).
#include "fuzz_input.h"
#include "openplace/io/occupancy_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto parts = fuzz::SplitParts(data, size, 2);
  fuzz::WriteInput("map.pgm", parts[1]);
  fuzz::WriteInput("map.png", parts[1]);
  const auto path = fuzz::WriteInput("map.yaml", parts[0]);
  fuzz::ExpectCleanRefusal([&] { ReadOccupancyMap(path); });
  return 0;
}
