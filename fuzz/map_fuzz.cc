// Fuzz target: a map directory: map.json, then (after a ===== line) embeddings.bin.
#include "fuzz_input.h"
#include "openplace/detect/map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto parts = fuzz::SplitParts(data, size, 2);
  fuzz::WriteInput("embeddings.bin", parts[1]);
  fuzz::WriteInput("map.json", parts[0]);
  fuzz::ExpectCleanRefusal([&] { ReadMap(fuzz::ScratchDir()); });
  return 0;
}
