// Checks against the tiny CLIP fixtures of tools/make_clip_fixtures.py (a
// plain-torch reference written independently of this code): the tokenizer
// reproduces the reference token ids and every model file loads with the
// tensor names and shapes of its layout.
#include <cblas.h>
#include <gtest/gtest.h>
#include <tuple>

#include <nlohmann/json.hpp>

#include "openplace/encode/clip_model.h"
#include "openplace/encode/clip_preprocess.h"
#include "openplace/encode/clip_tokenizer.h"
#include "openplace/io/safetensors.h"
#include "openplace/io/png.h"
#include "openplace/testing/test_util.h"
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

TEST(ClipFixtures, TokenizerMatchesAnIndependentReferenceOnVariedStrings) {
  // tools/make_clip_fixtures.py: CLIP's simple_tokenizer logic with Python's `regex` Unicode classes.
  const auto ref = nlohmann::json::parse(ReadFileToString(kFixtures / "tokenizer_reference.json"));
  const ClipTokenizer tokenizer(kFixtures / "hf_quickgelu" / "vocab.json", kFixtures / "hf_quickgelu" / "merges.txt");
  ASSERT_GE(ref["strings"].size(), 200u);
  int mismatches = 0;
  for (size_t i = 0; i < ref["strings"].size(); ++i) {
    const std::string text = ref["strings"][i].get<std::string>();
    const auto expected = ref["token_ids"][i].get<std::vector<int32_t>>();
    const auto got = tokenizer.EncodeForModel(text, ref["context"].get<int>());
    if (got != expected) {
      ++mismatches;
      ADD_FAILURE() << "string " << i << ": \"" << text << "\"";
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(ClipFixtures, ModelsLoadWithTheirLayoutsNamesAndShapes) {
  for (const char* model : {"hf_quickgelu", "hf_gelu_f16_sharded"}) {
    const SafeTensors st = SafeTensors::Open(kFixtures / model);
    const auto config = nlohmann::json::parse(ReadFileToString(kFixtures / model / "config.json"));
    const int64_t vw = config["vision_config"]["hidden_size"], tw = config["text_config"]["hidden_size"];
    const int64_t patch = config["vision_config"]["patch_size"], proj = config["projection_dim"];
    EXPECT_EQ(st.Get("vision_model.embeddings.patch_embedding.weight", {vw, 3, patch, patch}).numel(),
              vw * 3 * patch * patch);
    st.Get("visual_projection.weight", {proj, vw});
    st.Get("text_projection.weight", {proj, tw});
    st.Get("text_model.encoder.layers.1.self_attn.q_proj.weight", {tw, tw});
    EXPECT_EQ(st.Get("logit_scale").numel(), 1);
  }
  EXPECT_EQ(SafeTensors::Open(kFixtures / "hf_gelu_f16_sharded").Get("logit_scale").dtype, TensorDType::kF16);
  const SafeTensors openai = SafeTensors::Open(kFixtures / "openai" / "model.safetensors");
  openai.Get("visual.transformer.resblocks.0.attn.in_proj_weight", {192, 64});
  openai.Get("text_projection", {64, 16});
  const SafeTensors longclip = SafeTensors::Open(kFixtures / "longclip" / "model.safetensors");
  longclip.Get("positional_embedding", {248, 64});
  longclip.Get("positional_embedding_res", {248, 64});
}

// Relative error of a against b: |a - b| / |b|.
double RelativeError(const Eigen::VectorXf& a, const std::vector<float>& b) {
  const Eigen::Map<const Eigen::VectorXf> ref(b.data(), long(b.size()));
  return double((a - ref).norm() / ref.norm());
}

TEST(ClipFixtures, TowersMatchTheTorchReference) {
  for (const char* model : {"hf_quickgelu", "hf_gelu_f16_sharded", "openai", "longclip"}) {
    const nlohmann::json ref = Reference(model);
    const ClipModel clip = ClipModel::Load(kFixtures / model);
    EXPECT_EQ(clip.config().context, ref["config"]["context"].get<int>()) << model;
    EXPECT_NEAR(clip.logit_scale(), ref["logit_scale"].get<double>(), 1e-3 * ref["logit_scale"].get<double>()) << model;
    for (size_t i = 0; i < ref["token_ids"].size(); ++i) {
      const Eigen::VectorXf e = clip.EncodeTokens(ref["token_ids"][i].get<std::vector<int32_t>>());
      EXPECT_LE(RelativeError(e, ref["text_embeds"][i].get<std::vector<float>>()), 1e-4) << model << " text " << i;
    }
    for (size_t i = 0; i < ref["pixel_values"].size(); ++i) {
      const Eigen::VectorXf e = clip.EncodeImage(ref["pixel_values"][i].get<std::vector<float>>());
      EXPECT_LE(RelativeError(e, ref["image_embeds"][i].get<std::vector<float>>()), 1e-4) << model << " image " << i;
    }
  }
}

// Batches (of different text lengths, cut at the last end token) give each
// input the reference's embedding, in input order, with one and two threads.
TEST(ClipFixtures, BatchesMatchTheReferenceRowByRow) {
  for (const char* model : {"hf_quickgelu", "longclip"}) {
    const nlohmann::json ref = Reference(model);
    const ClipModel clip = ClipModel::Load(kFixtures / model);
    std::vector<std::vector<int32_t>> texts;
    for (const auto& ids : ref["token_ids"]) texts.push_back(ids.get<std::vector<int32_t>>());
    std::vector<std::vector<float>> images;
    for (const auto& pixels : ref["pixel_values"]) images.push_back(pixels.get<std::vector<float>>());
    ASSERT_GE(texts.size(), 2u);
    for (const int threads : {1, 2}) {
      const int before = openblas_get_num_threads();
      openblas_set_num_threads(threads);
      const Eigen::MatrixXf t = clip.EncodeTokenBatch(texts), full = clip.EncodeTokenBatch(texts, true);
      const Eigen::MatrixXf v = clip.EncodeImages(images);
      EXPECT_EQ(openblas_get_num_threads(), threads) << "a pass must restore OpenBLAS's thread count";
      openblas_set_num_threads(before);
      ASSERT_EQ(t.rows(), Eigen::Index(texts.size()));
      for (size_t i = 0; i < texts.size(); ++i) {
        const auto expected = ref["text_embeds"][i].get<std::vector<float>>();
        EXPECT_LE(RelativeError(t.row(Eigen::Index(i)).transpose(), expected), 1e-4) << model << " text " << i;
        EXPECT_LE(RelativeError(full.row(Eigen::Index(i)).transpose(), expected), 1e-4) << model << " full " << i;
      }
      for (size_t i = 0; i < images.size(); ++i) {
        const auto expected = ref["image_embeds"][i].get<std::vector<float>>();
        EXPECT_LE(RelativeError(v.row(Eigen::Index(i)).transpose(), expected), 1e-4) << model << " image " << i;
      }
    }
  }
}

TEST(ClipFixtures, PreprocessingMatchesPillowAndTorchvision) {
  const nlohmann::json ref = Reference("hf_quickgelu");
  const int size = ref["config"]["image_size"].get<int>();
  for (size_t i = 0; i < ref["images"].size(); ++i) {
    const fs::path png = kFixtures / "hf_quickgelu" / ref["images"][i].get<std::string>();
    // The fixtures are RGB PNGs; read them as RGB through the renderer's image type.
    const Image8 image = ReadPngRgb8(png);
    const std::vector<float> pixels = ClipPreprocess(image, size);
    const std::vector<float> expected = ref["pixel_values"][i].get<std::vector<float>>();
    ASSERT_EQ(pixels.size(), expected.size());
    double worst = 0;
    for (size_t k = 0; k < pixels.size(); ++k) worst = std::max(worst, double(std::abs(pixels[k] - expected[k])));
    EXPECT_LT(worst, 1e-5) << png;  // exact to float rounding: the same 8-bit values as Pillow
  }
}

TEST(ClipFixtures, LoadingNamesTheFirstMismatch) {
  const auto dir = testing_util::ScratchDir();
  // The HF model without its config, and an OpenAI model with one tensor of the wrong shape.
  std::filesystem::copy(kFixtures / "hf_quickgelu" / "model.safetensors", dir / "model.safetensors");
  testing_util::ExpectFileError([&] { ClipModel::Load(dir); }, "config.json");
  const SafeTensors st = SafeTensors::Open(kFixtures / "openai" / "model.safetensors");
  std::vector<TensorData> tensors;
  for (const auto& name : st.Names()) {
    const TensorView& t = st.Get(name);
    TensorData d{name, t.dtype, t.shape, std::vector<uint8_t>(t.data, t.data + t.bytes)};
    if (name == "ln_final.weight") d = {name, TensorDType::kF32, {3}, std::vector<uint8_t>(12, 0)};
    tensors.push_back(std::move(d));
  }
  WriteSafeTensors(dir / "bad.safetensors", tensors);
  testing_util::ExpectFileError([&] { ClipModel::Load(dir / "bad.safetensors"); },
                                "ln_final.weight has shape [3], expected [64]");
}

TEST(ClipFixtures, DamagedConfigsAreFileErrorsNotCrashes) {
  // patch_size 0 divided by zero; huge image sizes overflowed the grid; 1e-320 reads as 0.
  const std::string config = ReadFileToString(kFixtures / "hf_quickgelu" / "config.json");
  for (const auto& [key, value, needle] :
       std::vector<std::tuple<std::string, nlohmann::json, std::string>>{{"patch_size", 0, "patch size"},
                                                                         {"patch_size", 1e-320, "patch"},
                                                                         {"image_size", 524288, "image size"},
                                                                         {"hidden_size", -1, "width"}}) {
    const auto dir = testing_util::ScratchDir();
    std::filesystem::copy(kFixtures / "hf_quickgelu" / "model.safetensors", dir / "model.safetensors");
    auto j = nlohmann::json::parse(config);
    j["vision_config"][key] = value;
    testing_util::WriteBytes(dir / "config.json", j.dump());
    testing_util::ExpectFileError([&] { ClipModel::Load(dir); }, needle);
  }
}

}  // namespace
}  // namespace openplace
