// Fuzz target: a 2D map image read on its own: the same bytes as PGM and as PNG.
#include "fuzz_input.h"
#include "openplace/io/occupancy_map.h"
#include "openplace/io/png.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto pgm = fuzz::WriteInput("in.pgm", bytes);
  fuzz::ExpectCleanRefusal([&] { ReadOccupancyMap(pgm, 0.05); });
  const auto png = fuzz::WriteInput("in.png", bytes);
  fuzz::ExpectCleanRefusal([&] { ReadOccupancyMap(png, 0.05); });
  fuzz::ExpectCleanRefusal([&] { ReadPngRgb8(png, 4'000'000); });
  fuzz::ExpectCleanRefusal([&] { ReadPngGray16(png, 4'000'000); });
  return 0;
}
