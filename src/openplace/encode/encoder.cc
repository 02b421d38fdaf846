#include "openplace/encode/encoder.h"

#include "openplace/encode/clip_encoder.h"
#include "openplace/encode/lexical_encoder.h"
#include "openplace/util/error.h"

namespace openplace {

std::vector<std::string> EncoderNames() { return {"lexical", "clip"}; }

std::unique_ptr<Encoder> MakeEncoder(const EncoderSpec& spec) {
  if (spec.name == "lexical") {
    LexicalEncoderOptions options;
    options.wordnet_dir = spec.wordnet_dir;
    options.graph_cache_dir = spec.cache_dir;
    return std::make_unique<LexicalEncoder>(options);
  }
  if (spec.name == "clip") {
    Require(!spec.model.empty(),
            "the clip encoder needs a model (a CLIP model directory or a fetched repository id; see README)");
    return std::make_unique<ClipEncoder>(spec.model);
  }
  std::string known;
  for (const auto& name : EncoderNames()) known += (known.empty() ? "" : ", ") + name;
  throw Error("unknown encoder '" + spec.name + "' (known: " + known + ")");
}

}  // namespace openplace
