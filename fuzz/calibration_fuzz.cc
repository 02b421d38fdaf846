// Fuzz target: calibration files (openplace calibrate's output).
#include "fuzz_input.h"
#include "openplace/select/calibration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto path = fuzz::WriteInput("calibration.json", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ReadCalibration(path); });
  return 0;
}
