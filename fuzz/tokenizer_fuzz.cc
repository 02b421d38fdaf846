// Fuzz target: the CLIP tokenizer: vocab.json, merges.txt, then a text to encode (parts split by ===== lines).
#include "fuzz_input.h"
#include "openplace/encode/clip_tokenizer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto parts = fuzz::SplitParts(data, size, 3);
  const auto vocab = fuzz::WriteInput("vocab.json", parts[0]);
  const auto merges = fuzz::WriteInput("merges.txt", parts[1]);
  fuzz::ExpectCleanRefusal([&] {
    const ClipTokenizer tokenizer(vocab, merges);
    tokenizer.EncodeForModel(std::string(parts[2]), 77);
  });
  return 0;
}
