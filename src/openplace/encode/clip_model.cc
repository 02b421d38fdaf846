#include "openplace/encode/clip_model.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "openplace/encode/safetensors.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

using Linear = ClipModel::Linear;
using Norm = ClipModel::Norm;
using Block = ClipModel::Block;

using Param = ClipModel::Param;

Param Owned(std::vector<float> values) {
  Param p;
  p.own = std::make_shared<std::vector<float>>(std::move(values));
  p.p = p.own->data();
  p.n = p.own->size();
  return p;
}

// The tensor in place when it is float32 (aligned), else a float32 copy.
Param Tensor(const SafeTensors& st, const std::string& name, const std::vector<int64_t>& shape) {
  const TensorView& t = st.Get(name, shape);
  if (t.dtype == TensorDType::kF32 && reinterpret_cast<uintptr_t>(t.data) % alignof(float) == 0) {
    Param p;
    p.p = reinterpret_cast<const float*>(t.data);
    p.n = size_t(t.numel());
    return p;
  }
  return Owned(t.ToFloat());
}

// Rows [begin, begin + count) of a row-major [rows][cols] parameter, without a copy.
Param Rows(const Param& whole, size_t begin, size_t count, size_t cols) {
  Param p = whole;
  p.p = whole.p + begin * cols;
  p.n = count * cols;
  return p;
}

// Y[n][out] = X[n][in] W^T + b (sgemm).
void Apply(const Linear& l, const float* x, int n, float* y) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, l.out, l.in, 1.0f, x, l.in, l.w.data(), l.in, 0.0f, y, l.out);
  if (!l.b.empty()) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < l.out; ++j) y[size_t(i) * l.out + j] += l.b[size_t(j)];
    }
  }
}

void LayerNorm(const Norm& norm, const float* x, int n, int d, double eps, float* y) {
  for (int i = 0; i < n; ++i) {
    const float* row = x + size_t(i) * d;
    double mean = 0, var = 0;
    for (int j = 0; j < d; ++j) mean += row[j];
    mean /= d;
    for (int j = 0; j < d; ++j) var += (row[j] - mean) * (row[j] - mean);
    var /= d;
    const double inv = 1.0 / std::sqrt(var + eps);
    for (int j = 0; j < d; ++j) y[size_t(i) * d + j] = float((row[j] - mean) * inv) * norm.w[size_t(j)] + norm.b[size_t(j)];
  }
}

// One pre-norm residual block on x[n][d], in place: x += attn(ln1(x)); x += mlp(ln2(x)).
void RunBlock(const Block& b, const ClipTowerConfig& cfg, bool causal, int n, std::vector<float>& x) {
  const int d = cfg.width, heads = cfg.heads, hd = d / heads;
  std::vector<float> y(size_t(n) * d), q(size_t(n) * d), k(size_t(n) * d), v(size_t(n) * d), att(size_t(n) * d);
  LayerNorm(b.ln1, x.data(), n, d, cfg.eps, y.data());
  Apply(b.q, y.data(), n, q.data());
  Apply(b.k, y.data(), n, k.data());
  Apply(b.v, y.data(), n, v.data());
  const float scale = 1.0f / std::sqrt(float(hd));
  std::vector<float> scores(size_t(n) * n);
  for (int h = 0; h < heads; ++h) {
    // scores = Q_h K_h^T * scale (strided views into q and k).
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, n, hd, scale, q.data() + h * hd, d, k.data() + h * hd, d,
                0.0f, scores.data(), n);
    for (int i = 0; i < n; ++i) {
      float* row = scores.data() + size_t(i) * n;
      const int limit = causal ? i + 1 : n;
      float top = -INFINITY;
      for (int j = 0; j < limit; ++j) top = std::max(top, row[j]);
      double total = 0;
      for (int j = 0; j < limit; ++j) total += (row[j] = std::exp(row[j] - top));
      for (int j = 0; j < limit; ++j) row[j] = float(row[j] / total);
      for (int j = limit; j < n; ++j) row[j] = 0;
    }
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, hd, n, 1.0f, scores.data(), n, v.data() + h * hd, d, 0.0f,
                att.data() + h * hd, d);
  }
  Apply(b.o, att.data(), n, y.data());
  for (size_t i = 0; i < x.size(); ++i) x[i] += y[i];
  LayerNorm(b.ln2, x.data(), n, d, cfg.eps, y.data());
  std::vector<float> hidden(size_t(n) * b.fc1.out);
  Apply(b.fc1, y.data(), n, hidden.data());
  for (float& h : hidden) {
    h = cfg.quick_gelu ? h / (1.0f + std::exp(-1.702f * h)) : float(0.5 * h * (1.0 + std::erf(h / std::sqrt(2.0))));
  }
  Apply(b.fc2, hidden.data(), n, y.data());
  for (size_t i = 0; i < x.size(); ++i) x[i] += y[i];
}

Linear LinearFrom(const SafeTensors& st, const std::string& w, const std::string& b, int out, int in) {
  Linear l;
  l.in = in;
  l.out = out;
  l.w = Tensor(st, w, {out, in});
  if (!b.empty()) l.b = Tensor(st, b, {out});
  return l;
}

Norm NormFrom(const SafeTensors& st, const std::string& prefix, int d) {
  return {Tensor(st, prefix + ".weight", {d}), Tensor(st, prefix + ".bias", {d})};
}

int CountBlocks(const SafeTensors& st, const std::string& prefix, const std::string& suffix) {
  int n = 0;
  while (st.Find(prefix + std::to_string(n) + suffix)) ++n;
  return n;
}

}  // namespace

ClipModel ClipModel::Load(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  ClipModel m;
  ClipConfig& c = m.config_;
  const SafeTensors st = SafeTensors::Open(path);
  const fs::path config_path = fs::is_directory(path) ? path / "config.json" : fs::path();
  const std::string where = path.string();
  if (st.Find("vision_model.embeddings.patch_embedding.weight")) {
    c.layout = "hf";
    if (config_path.empty() || !fs::exists(config_path)) throw FileError(where, "a Hugging Face CLIP model needs its config.json");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadFileToString(config_path));
      const auto& v = j.at("vision_config");
      const auto& t = j.at("text_config");
      c.vision = {v.at("hidden_size").get<int>(), v.at("num_hidden_layers").get<int>(), v.at("num_attention_heads").get<int>(),
                  v.at("intermediate_size").get<int>(), v.value("hidden_act", "quick_gelu") == "quick_gelu",
                  v.value("layer_norm_eps", 1e-5)};
      c.text = {t.at("hidden_size").get<int>(), t.at("num_hidden_layers").get<int>(), t.at("num_attention_heads").get<int>(),
                t.at("intermediate_size").get<int>(), t.value("hidden_act", "quick_gelu") == "quick_gelu",
                t.value("layer_norm_eps", 1e-5)};
      for (const auto* tower : {&v, &t}) {
        const std::string act = tower->value("hidden_act", "quick_gelu");
        if (act != "quick_gelu" && act != "gelu") throw FileError(config_path.string(), "unsupported hidden_act " + act);
      }
      c.image_size = v.at("image_size").get<int>();
      c.patch = v.at("patch_size").get<int>();
      c.context = t.at("max_position_embeddings").get<int>();
      c.vocab = t.at("vocab_size").get<int>();
      c.projection = j.at("projection_dim").get<int>();
    } catch (const nlohmann::json::exception& e) {
      throw FileError(config_path.string(), std::string("bad CLIP config: ") + e.what());
    }
    const int vw = c.vision.width, tw = c.text.width, grid = c.image_size / c.patch;
    m.patch_w_ = Tensor(st, "vision_model.embeddings.patch_embedding.weight", {vw, 3, c.patch, c.patch});
    m.class_embedding_ = Tensor(st, "vision_model.embeddings.class_embedding", {vw});
    m.vision_positions_ = Tensor(st, "vision_model.embeddings.position_embedding.weight", {grid * grid + 1, vw});
    m.pre_norm_ = NormFrom(st, "vision_model.pre_layrnorm", vw);
    m.post_norm_ = NormFrom(st, "vision_model.post_layernorm", vw);
    m.vision_projection_ = LinearFrom(st, "visual_projection.weight", "", c.projection, vw);
    m.token_embedding_ = Tensor(st, "text_model.embeddings.token_embedding.weight", {c.vocab, tw});
    m.text_positions_ = Tensor(st, "text_model.embeddings.position_embedding.weight", {c.context, tw});
    m.final_norm_ = NormFrom(st, "text_model.final_layer_norm", tw);
    m.text_projection_ = LinearFrom(st, "text_projection.weight", "", c.projection, tw);
    for (const auto& [tower, cfg, blocks] : {std::tuple{"vision_model", &c.vision, &m.vision_blocks_},
                                             std::tuple{"text_model", &c.text, &m.text_blocks_}}) {
      for (int i = 0; i < cfg->layers; ++i) {
        const std::string p = std::string(tower) + ".encoder.layers." + std::to_string(i) + ".";
        const int d = cfg->width;
        Block b;
        b.ln1 = NormFrom(st, p + "layer_norm1", d);
        b.ln2 = NormFrom(st, p + "layer_norm2", d);
        b.q = LinearFrom(st, p + "self_attn.q_proj.weight", p + "self_attn.q_proj.bias", d, d);
        b.k = LinearFrom(st, p + "self_attn.k_proj.weight", p + "self_attn.k_proj.bias", d, d);
        b.v = LinearFrom(st, p + "self_attn.v_proj.weight", p + "self_attn.v_proj.bias", d, d);
        b.o = LinearFrom(st, p + "self_attn.out_proj.weight", p + "self_attn.out_proj.bias", d, d);
        b.fc1 = LinearFrom(st, p + "mlp.fc1.weight", p + "mlp.fc1.bias", cfg->mlp, d);
        b.fc2 = LinearFrom(st, p + "mlp.fc2.weight", p + "mlp.fc2.bias", d, cfg->mlp);
        blocks->push_back(std::move(b));
      }
    }
  } else if (st.Find("visual.conv1.weight")) {
    c.layout = "openai";
    // Shapes give the architecture (as CLIP's build_model does).
    const TensorView& conv = st.Get("visual.conv1.weight");
    if (conv.shape.size() != 4 || conv.shape[1] != 3) throw FileError(where, "visual.conv1.weight is not [width, 3, p, p]");
    const int vw = int(conv.shape[0]);
    c.patch = int(conv.shape[2]);
    const TensorView& vpos = st.Get("visual.positional_embedding");
    const int grid = int(std::lround(std::sqrt(double(vpos.shape.at(0) - 1))));
    c.image_size = grid * c.patch;
    const TensorView& tok = st.Get("token_embedding.weight");
    c.vocab = int(tok.shape.at(0));
    const int tw = int(tok.shape.at(1));
    c.context = int(st.Get("positional_embedding").shape.at(0));
    c.projection = int(st.Get("text_projection").shape.at(1));
    c.long_clip = st.Find("positional_embedding_res") != nullptr;
    c.vision = {vw, CountBlocks(st, "visual.transformer.resblocks.", ".ln_1.weight"), std::max(1, vw / 64), 4 * vw, true, 1e-5};
    c.text = {tw, CountBlocks(st, "transformer.resblocks.", ".ln_1.weight"), std::max(1, tw / 64), 4 * tw, true, 1e-5};
    if (const TensorView* fc = st.Find("visual.transformer.resblocks.0.mlp.c_fc.weight")) c.vision.mlp = int(fc->shape.at(0));
    if (const TensorView* fc = st.Find("transformer.resblocks.0.mlp.c_fc.weight")) c.text.mlp = int(fc->shape.at(0));
    m.patch_w_ = Tensor(st, "visual.conv1.weight", {vw, 3, c.patch, c.patch});
    m.class_embedding_ = Tensor(st, "visual.class_embedding", {vw});
    m.vision_positions_ = Tensor(st, "visual.positional_embedding", {grid * grid + 1, vw});
    m.pre_norm_ = NormFrom(st, "visual.ln_pre", vw);
    m.post_norm_ = NormFrom(st, "visual.ln_post", vw);
    // OpenAI projections are x @ proj ([in, out]); stored here as Linear [out, in].
    const auto transposed = [&](const std::string& name, int in, int out) {
      const Param p = Tensor(st, name, {in, out});
      std::vector<float> w(size_t(in) * out);
      for (int i = 0; i < in; ++i) {
        for (int o = 0; o < out; ++o) w[size_t(o) * in + i] = p[size_t(i) * out + o];
      }
      Linear l;
      l.in = in;
      l.out = out;
      l.w = Owned(std::move(w));
      return l;
    };
    m.vision_projection_ = transposed("visual.proj", vw, c.projection);
    m.token_embedding_ = Tensor(st, "token_embedding.weight", {c.vocab, tw});
    m.text_positions_ = Tensor(st, "positional_embedding", {c.context, tw});
    if (c.long_clip) m.text_positions_res_ = Tensor(st, "positional_embedding_res", {c.context, tw});
    m.final_norm_ = NormFrom(st, "ln_final", tw);
    m.text_projection_ = transposed("text_projection", tw, c.projection);
    for (const auto& [prefix, cfg, blocks] : {std::tuple{"visual.transformer.resblocks.", &c.vision, &m.vision_blocks_},
                                              std::tuple{"transformer.resblocks.", &c.text, &m.text_blocks_}}) {
      for (int i = 0; i < cfg->layers; ++i) {
        const std::string p = std::string(prefix) + std::to_string(i) + ".";
        const int d = cfg->width;
        Block b;
        b.ln1 = NormFrom(st, p + "ln_1", d);
        b.ln2 = NormFrom(st, p + "ln_2", d);
        const Param in_w = Tensor(st, p + "attn.in_proj_weight", {3 * d, d});
        const Param in_b = Tensor(st, p + "attn.in_proj_bias", {3 * d});
        Linear* parts[3] = {&b.q, &b.k, &b.v};
        for (int s = 0; s < 3; ++s) {  // q, k, v are consecutive row blocks of in_proj
          parts[s]->in = parts[s]->out = d;
          parts[s]->w = Rows(in_w, size_t(s) * d, size_t(d), size_t(d));
          parts[s]->b = Rows(in_b, size_t(s) * d, size_t(d), 1);
        }
        b.o = LinearFrom(st, p + "attn.out_proj.weight", p + "attn.out_proj.bias", d, d);
        b.fc1 = LinearFrom(st, p + "mlp.c_fc.weight", p + "mlp.c_fc.bias", cfg->mlp, d);
        b.fc2 = LinearFrom(st, p + "mlp.c_proj.weight", p + "mlp.c_proj.bias", d, cfg->mlp);
        blocks->push_back(std::move(b));
      }
    }
  } else {
    throw FileError(where, "not a CLIP checkpoint (neither vision_model.* nor visual.conv1.weight)");
  }
  if (c.vision.heads < 1 || c.vision.width % c.vision.heads || c.text.heads < 1 || c.text.width % c.text.heads) {
    throw FileError(where, "widths are not divisible by the head counts");
  }
  m.logit_scale_ = std::exp(double(st.Get("logit_scale").ToFloat().at(0)));
  m.weights_ = st;  // the Params point into these mappings
  return m;
}

Eigen::VectorXf ClipModel::EncodeImage(const std::vector<float>& pixels) const {
  const ClipConfig& c = config_;
  const int s = c.image_size, p = c.patch, grid = s / p, vw = c.vision.width, n = grid * grid + 1;
  Require(pixels.size() == size_t(3) * s * s, "clip: an image must be 3 x " + std::to_string(s) + " x " + std::to_string(s));
  // Patch embedding as one product: patches [grid^2][3 p p] times W^T.
  std::vector<float> patches(size_t(grid) * grid * 3 * p * p);
  for (int gy = 0; gy < grid; ++gy) {
    for (int gx = 0; gx < grid; ++gx) {
      float* out = patches.data() + (size_t(gy) * grid + gx) * 3 * p * p;
      for (int ch = 0; ch < 3; ++ch) {
        for (int y = 0; y < p; ++y) {
          for (int x = 0; x < p; ++x) *out++ = pixels[(size_t(ch) * s + gy * p + y) * s + gx * p + x];
        }
      }
    }
  }
  std::vector<float> x(size_t(n) * vw);
  std::copy(class_embedding_.data(), class_embedding_.data() + class_embedding_.size(), x.begin());
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, grid * grid, vw, 3 * p * p, 1.0f, patches.data(), 3 * p * p,
              patch_w_.data(), 3 * p * p, 0.0f, x.data() + vw, vw);
  for (size_t i = 0; i < x.size(); ++i) x[i] += vision_positions_[i];
  std::vector<float> y(x.size());
  LayerNorm(pre_norm_, x.data(), n, vw, c.vision.eps, y.data());
  x.swap(y);
  for (const Block& b : vision_blocks_) RunBlock(b, c.vision, false, n, x);
  std::vector<float> pooled(static_cast<size_t>(vw)), out(static_cast<size_t>(c.projection));
  LayerNorm(post_norm_, x.data(), 1, vw, c.vision.eps, pooled.data());
  Apply(vision_projection_, pooled.data(), 1, out.data());
  return Eigen::Map<Eigen::VectorXf>(out.data(), long(out.size()));
}

Eigen::VectorXf ClipModel::EncodeTokens(const std::vector<int32_t>& ids) const {
  const ClipConfig& c = config_;
  const int n = c.context, tw = c.text.width;
  Require(ids.size() == size_t(n), "clip: a text must be " + std::to_string(n) + " token ids");
  std::vector<float> x(size_t(n) * tw);
  size_t end = 0;
  for (int i = 0; i < n; ++i) {
    Require(ids[size_t(i)] >= 0 && ids[size_t(i)] < c.vocab, "clip: token id out of range");
    if (ids[size_t(i)] > ids[end]) end = size_t(i);
    // Long-CLIP: positions from 20 on use positional_embedding_res.
    const float* pos = (c.long_clip && i >= 20 ? text_positions_res_ : text_positions_).data() + size_t(i) * tw;
    const float* tok = token_embedding_.data() + size_t(ids[size_t(i)]) * tw;
    for (int j = 0; j < tw; ++j) x[size_t(i) * tw + j] = tok[j] + pos[j];
  }
  for (const Block& b : text_blocks_) RunBlock(b, c.text, true, n, x);
  std::vector<float> pooled(static_cast<size_t>(tw)), out(static_cast<size_t>(c.projection));
  LayerNorm(final_norm_, x.data() + end * tw, 1, tw, c.text.eps, pooled.data());
  Apply(text_projection_, pooled.data(), 1, out.data());
  return Eigen::Map<Eigen::VectorXf>(out.data(), long(out.size()));
}

}  // namespace openplace
