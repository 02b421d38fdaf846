// Fuzz target: score files of openplace conformal (JSONL), with and without truth.
#include "fuzz_input.h"
#include "openplace/select/score_lines.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto path = fuzz::WriteInput("scores.jsonl", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ReadScoreLines(path, true); });
  fuzz::ExpectCleanRefusal([&] { ReadScoreLines(path, false); });
  return 0;
}
