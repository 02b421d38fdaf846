// Fuzz target: instruction banks (JSONL).
#include "fuzz_input.h"
#include "openplace/detect/instructions.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto path = fuzz::WriteInput("bank.jsonl", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ReadInstructions(path); });
  return 0;
}
