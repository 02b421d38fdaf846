// Fuzz target: XYZ / CSV / TXT point lists; the first byte picks the extension (the reader's dialect).
#include "fuzz_input.h"
#include "openplace/io/read.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  ReadOptions options;
  options.max_points = 2'000'000;  // mesh sampling and counts stay within the fuzzer's memory
  options.read_label_sidecar = false;
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".xyz", ".csv", ".txt", ".pts", ".xyzrgb"};
  const std::string name = std::string("in") + kExtensions[data[0] % 5];
  const auto path = fuzz::WriteInput(name, {reinterpret_cast<const char*>(data + 1), size - 1});
  fuzz::ExpectCleanRefusal([&] { ReadPointCloud(path, options); });
  return 0;
}
