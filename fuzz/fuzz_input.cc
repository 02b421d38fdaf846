#include "fuzz_input.h"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "openplace/util/logging.h"
#include "openplace/util/memory.h"

namespace openplace::fuzz {

namespace {

struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    dir = base / ("openplace-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

void Init() {
  static const bool done = [] {
    SetMemoryBudgetBytes(uint64_t(512) << 20);
    SetLogSink([](LogLevel, std::string_view) {});
    return true;
  }();
  (void)done;
}

const std::filesystem::path& ScratchDir() {
  static Scratch scratch;
  return scratch.dir;
}

std::filesystem::path WriteInput(const std::string& name, std::string_view bytes) {
  const std::filesystem::path path = ScratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  return path;
}

std::vector<std::string_view> SplitParts(const uint8_t* data, size_t size, size_t parts) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> out;
  while (out.size() + 1 < parts) {
    const size_t at = rest.find(kPartMarker);
    if (at == std::string_view::npos) break;
    out.push_back(rest.substr(0, at));
    rest.remove_prefix(at + kPartMarker.size());
  }
  out.push_back(rest);
  out.resize(parts);
  return out;
}

}  // namespace openplace::fuzz
