// Checks against the tiny CLIP fixtures of tools/make_clip_fixtures.py (a
// plain-torch reference written independently of this code): the tokenizer
// reproduces the reference token ids and every model file loads with the
// tensor names and shapes of its layout.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "openplace/encode/clip_tokenizer.h"
#include "openplace/encode/safetensors.h"
#include "openplace/util/atomic_file.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

const fs::path kFixtures = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "clip";

nlohmann::json Reference(const std::string& model) {
  return nlohmann::json::parse(ReadFileToString(kFixtures / model / "reference.json"));
}

TEST(ClipFixtures, TokenizerMatchesTheReference) {
  for (const char* model : {"hf_quickgelu", "hf_gelu_f16_sharded", "openai", "longclip"}) {
    const nlohmann::json ref = Reference(model);
    const ClipTokenizer tokenizer(kFixtures / model / "vocab.json", kFixtures / model / "merges.txt");
    const int context = ref["config"]["context"].get<int>();
    for (size_t i = 0; i < ref["texts"].size(); ++i) {
      EXPECT_EQ(tokenizer.EncodeForModel(ref["texts"][i].get<std::string>(), context),
                ref["token_ids"][i].get<std::vector<int32_t>>())
          << model << ": " << ref["texts"][i];
    }
  }
}

TEST(ClipFixtures, ModelsLoadWithTheirLayoutsNamesAndShapes) {
  for (const char* model : {"hf_quickgelu", "hf_gelu_f16_sharded"}) {
    const SafeTensors st = SafeTensors::Open(kFixtures / model);
    const auto config = nlohmann::json::parse(ReadFileToString(kFixtures / model / "config.json"));
    const int64_t vw = config["vision_config"]["hidden_size"], tw = config["text_config"]["hidden_size"];
    const int64_t patch = config["vision_config"]["patch_size"], proj = config["projection_dim"];
    EXPECT_EQ(st.Get("vision_model.embeddings.patch_embedding.weight", {vw, 3, patch, patch}).numel(), vw * 3 * patch * patch);
    st.Get("visual_projection.weight", {proj, vw});
    st.Get("text_projection.weight", {proj, tw});
    st.Get("text_model.encoder.layers.1.self_attn.q_proj.weight", {tw, tw});
    EXPECT_EQ(st.Get("logit_scale").numel(), 1);
  }
  EXPECT_EQ(SafeTensors::Open(kFixtures / "hf_gelu_f16_sharded").Get("logit_scale").dtype, TensorDType::kF16);
  const SafeTensors openai = SafeTensors::Open(kFixtures / "openai" / "model.safetensors");
  openai.Get("visual.transformer.resblocks.0.attn.in_proj_weight", {96, 32});
  openai.Get("text_projection", {32, 16});
  const SafeTensors longclip = SafeTensors::Open(kFixtures / "longclip" / "model.safetensors");
  longclip.Get("positional_embedding", {248, 32});
  longclip.Get("positional_embedding_res", {248, 32});
}

}  // namespace
}  // namespace openplace
