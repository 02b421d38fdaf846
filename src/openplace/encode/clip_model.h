#pragma once
// CLIP's two towers on the CPU (matrix products through OpenBLAS sgemm):
// a ViT image tower (patch embedding, class token, positions, pre-norm,
// pre-norm residual blocks, post-norm on the class token, projection) and a
// causal text transformer (token and position embeddings, blocks, final norm,
// pooling at the end token, projection). Loads Hugging Face CLIPModel
// directories (config.json + safetensors) and OpenAI / Long-CLIP state dicts
// saved as safetensors (architecture inferred from tensor shapes, heads =
// width / 64 as in CLIP's code). Every expected tensor is checked by name and
// shape; float32 weights are used in place in the memory-mapped file, float16
// ones are converted to float32 once at load.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "openplace/io/safetensors.h"

#include <Eigen/Core>

namespace openplace {

struct ClipTowerConfig {
  int width = 0, layers = 0, heads = 0, mlp = 0;
  bool quick_gelu = true;  // hidden_act quick_gelu (OpenAI) or gelu
  double eps = 1e-5;       // layer_norm_eps
};

struct ClipConfig {
  ClipTowerConfig vision, text;
  int image_size = 224, patch = 16, context = 77, vocab = 49408, projection = 512;
  bool long_clip = false;  // positional_embedding_res for positions from 20 on
  std::string layout;      // "hf" or "openai"
};

class ClipModel {
 public:
  // A model directory (HF: config.json + model.safetensors or shards) or an
  // OpenAI-layout .safetensors file / directory. Throws FileError naming the
  // first missing tensor or shape mismatch.
  static ClipModel Load(const std::filesystem::path& path);

  // Preprocessed pixels, channel-major [3][image_size][image_size] -> projected embedding.
  Eigen::VectorXf EncodeImage(const std::vector<float>& pixels) const;
  // Token ids of length context (start ... end, padding) -> projected embedding,
  // pooled at the first position holding the largest id (the end token).
  Eigen::VectorXf EncodeTokens(const std::vector<int32_t>& ids) const;

  // Batches: one row per input. The linear layers run on the whole batch at
  // once (each weight matrix packed once), so a batch of 8 costs less than 8
  // single calls. Text stops after the last end token of the batch unless
  // `full_context` (the result is the same; the benchmark uses it to time the
  // full-length pass).
  Eigen::MatrixXf EncodeImages(const std::vector<std::vector<float>>& images) const;
  Eigen::MatrixXf EncodeTokenBatch(const std::vector<std::vector<int32_t>>& texts, bool full_context = false) const;

  const ClipConfig& config() const { return config_; }
  double logit_scale() const { return logit_scale_; }  // exp of the stored log scale

  // A weight: float32 tensors point straight into the memory-mapped file
  // (no copy). The large float16 / bfloat16 matrices (the blocks' linear
  // layers, the token embedding) also stay in the mapping as stored, `half`
  // set and `p` null, and are widened block by block where they are used, so
  // a float16 model takes half the memory of a float32 one; the small ones and
  // re-arranged ones own a float32 copy.
  struct Param {
    const float* p = nullptr;
    size_t n = 0;
    const uint16_t* half = nullptr;  // float16 or bfloat16 values in the mapping
    bool bf16 = false;
    std::shared_ptr<std::vector<float>> own;
    // Values [begin, begin + count) as float32 into out (any storage).
    void Widen(size_t begin, size_t count, float* out) const;
    const float* data() const { return p; }
    size_t size() const { return n; }
    bool empty() const { return n == 0; }
    float operator[](size_t i) const { return p[i]; }  // float32 storage only
  };
  struct Linear {
    Param w;  // [out][in], row-major
    Param b;  // [out] or empty
    int in = 0, out = 0;
  };
  struct Norm {
    Param w, b;
  };
  struct Block {
    Norm ln1, ln2;
    Linear q, k, v, o, fc1, fc2;
  };

 private:
  // The two checkpoint layouts: Hugging Face CLIPModel (config.json and
  // vision_model.* / text_model.* tensors) and OpenAI's state dict (the
  // architecture from the tensor shapes). Each fills config_ and the weights.
  static void LoadHuggingFace(const SafeTensors& st, const std::filesystem::path& path, ClipModel& m);
  static void LoadOpenAi(const SafeTensors& st, const std::string& where, ClipModel& m);

  ClipConfig config_;
  SafeTensors weights_;  // keeps the mapped files alive for the Params that point into them
  // vision
  Param patch_w_;  // [width][3 * patch * patch]
  Param class_embedding_, vision_positions_;
  Norm pre_norm_, post_norm_;
  std::vector<Block> vision_blocks_;
  Linear vision_projection_;
  // text
  Param token_embedding_, text_positions_, text_positions_res_;
  std::vector<Block> text_blocks_;
  Norm final_norm_;
  Linear text_projection_;
  double logit_scale_ = 100;
};

}  // namespace openplace
