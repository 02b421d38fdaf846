#pragma once
// What every fuzz target shares. The readers take paths, so each input is
// written to a file in a scratch folder of this process's own first; inputs
// made of several files are split at a marker line.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

#include "openplace/util/error.h"

namespace openplace::fuzz {

// Called once per process: a small memory budget (a header that asks for
// more must be refused, not allocated) and no log output.
void Init();

// This process's scratch folder (under /dev/shm when it exists), made once
// and removed at exit.
const std::filesystem::path& ScratchDir();

// Writes `bytes` to ScratchDir() / name and returns the path.
std::filesystem::path WriteInput(const std::string& name, std::string_view bytes);

// The input cut at each line "=====" into at most `parts` pieces; the last
// piece keeps any further markers. Missing pieces are empty.
inline constexpr std::string_view kPartMarker = "\n=====\n";
std::vector<std::string_view> SplitParts(const uint8_t* data, size_t size, size_t parts);

// Runs `read`. An openplace::Error is how a bad input must be refused; any
// other exception (a raw library error, std::bad_alloc, out_of_range) is a
// finding, reported and aborted on so that the fuzzer keeps the input.
template <typename F>
void ExpectCleanRefusal(F&& read) {
  try {
    read();
  } catch (const openplace::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openplace fuzz: not an openplace::Error: %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
}

}  // namespace openplace::fuzz

// Each target defines this (libFuzzer's entry point).
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
