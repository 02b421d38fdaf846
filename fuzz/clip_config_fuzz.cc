// Fuzz target: a CLIP model's config.json, loaded with the tiny committed weights of tests/data/clip/hf_quickgelu.
#include <filesystem>
#include "fuzz_input.h"

#include "openplace/encode/clip_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto dir = fuzz::ScratchDir() / "clip";
  static const bool copied = [&] {
    std::filesystem::create_directories(dir);
    std::filesystem::copy_file(
        std::filesystem::path(OPENPLACE_SOURCE_DIR) / "tests/data/clip/hf_quickgelu/model.safetensors",
        dir / "model.safetensors", std::filesystem::copy_options::overwrite_existing);
    return true;
  }();
  (void)copied;
  fuzz::WriteInput("clip/config.json", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] { ClipModel::Load(dir); });
  return 0;
}
