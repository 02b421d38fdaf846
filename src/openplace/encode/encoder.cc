#include "openplace/encode/encoder.h"

#include "openplace/encode/lexical_encoder.h"
#include "openplace/util/error.h"

namespace openplace {

std::vector<std::string> EncoderNames() { return {"lexical"}; }

std::unique_ptr<Encoder> MakeEncoder(const EncoderSpec& spec) {
  if (spec.name == "lexical") {
    LexicalEncoderOptions options;
    options.wordnet_dir = spec.wordnet_dir;
    return std::make_unique<LexicalEncoder>(options);
  }
  std::string known;
  for (const auto& name : EncoderNames()) known += (known.empty() ? "" : ", ") + name;
  throw Error("unknown encoder '" + spec.name + "' (known: " + known + ")");
}

}  // namespace openplace
