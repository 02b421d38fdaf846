// Fuzz target: PLY point clouds and meshes (ascii, binary little and big endian, faces, labels).
#include "cloud_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  openplace::fuzz::Init();
  openplace::fuzz::ReadCloudInput("in.ply", {reinterpret_cast<const char*>(data), size});
  return 0;
}
