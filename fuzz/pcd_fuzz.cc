// Fuzz target: PCD point clouds (ascii, binary and binary_compressed).
#include "cloud_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  openplace::fuzz::Init();
  openplace::fuzz::ReadCloudInput("in.pcd", {reinterpret_cast<const char*>(data), size});
  return 0;
}
