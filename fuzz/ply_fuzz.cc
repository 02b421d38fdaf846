// Fuzz target: PLY point clouds and meshes (ascii, binary little and big endian, faces, labels).
#include "fuzz_input.h"
#include "openplace/io/read.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  ReadOptions options;
  options.max_points = 2'000'000;  // mesh sampling and counts stay within the fuzzer's memory
  options.read_label_sidecar = false;
  const auto path = fuzz::WriteInput("in.ply", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ReadPointCloud(path, options); });
  return 0;
}
