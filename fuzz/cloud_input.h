#pragma once
// The point-cloud targets' one step: `bytes` written as `name` and read by
// ReadPointCloud with limits that keep mesh sampling and counts within the
// fuzzer's memory.
#include <string>
#include <string_view>

#include "fuzz_input.h"
#include "openplace/io/read.h"

namespace openplace::fuzz {

inline void ReadCloudInput(const std::string& name, std::string_view bytes) {
  ReadOptions options;
  options.max_points = 2'000'000;
  options.read_label_sidecar = false;
  const auto path = WriteInput(name, bytes);
  ExpectCleanRefusal([&] { ReadPointCloud(path, options); });
}

}  // namespace openplace::fuzz
