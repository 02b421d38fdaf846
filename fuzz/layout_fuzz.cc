// Fuzz target: layouts: rooms.json, truth.json and synth --layout files (one reader).
#include "fuzz_input.h"
#include "openplace/io/layout.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto path = fuzz::WriteInput("rooms.json", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ReadLayout(path); });
  return 0;
}
