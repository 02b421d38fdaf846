// Fuzz target: a .safetensors file: header, tensors, and their conversion to float.
#include "fuzz_input.h"
#include "openplace/io/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  const auto path = fuzz::WriteInput("in.safetensors", {reinterpret_cast<const char*>(data), size});
  fuzz::ExpectCleanRefusal([&] {
    const SafeTensors st = SafeTensors::Open(path);
    for (const std::string& name : st.Names()) {
      const TensorView& t = st.Get(name);
      if (t.bytes <= (size_t(1) << 24)) t.ToFloat();
    }
  });
  return 0;
}
