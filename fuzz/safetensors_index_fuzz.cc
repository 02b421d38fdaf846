// Fuzz target: a sharded model: model.safetensors.index.json, then (after a ===== line) its shard shard-1.safetensors.
#include <filesystem>
#include "fuzz_input.h"

#include "openplace/io/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto parts = fuzz::SplitParts(data, size, 2);
  const auto dir = fuzz::ScratchDir() / "sharded";
  std::filesystem::create_directories(dir);
  fuzz::WriteInput("sharded/shard-1.safetensors", parts[1]);
  fuzz::WriteInput("sharded/model.safetensors.index.json", parts[0]);
  fuzz::ExpectCleanRefusal([&] { SafeTensors::Open(dir); });
  return 0;
}
