// Fuzz target: the body of POST /maps/NAME/query (openplace serve).
#include "fuzz_input.h"
#include "openplace/serve/query_request.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace openplace;
  fuzz::Init();
  fuzz::ExpectCleanRefusal([&] {
    try {
      std::string instruction;
      ParseQueryRequest(std::string(reinterpret_cast<const char*>(data), size), 1000, instruction);
    } catch (const BadRequest&) {
      // the server answers 400 naming the field
    }
  });
  return 0;
}
