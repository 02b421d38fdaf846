// Fuzz target: XYZ / CSV / TXT point lists; the first byte picks the extension (the reader's dialect).
#include <string>

#include "cloud_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  openplace::fuzz::Init();
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".xyz", ".csv", ".txt", ".pts", ".xyzrgb"};
  openplace::fuzz::ReadCloudInput(std::string("in") + kExtensions[data[0] % 5],
                                  {reinterpret_cast<const char*>(data + 1), size - 1});
  return 0;
}
