#include "openplace/encode/clip_model.h"

#include <cblas.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "openplace/io/json_number.h"
#include "openplace/io/safetensors.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/parallel.h"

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

// A large matrix: float32 or float16 / bfloat16 in place (2-byte aligned), else a float32 copy.
Param Matrix(const SafeTensors& st, const std::string& name, const std::vector<int64_t>& shape) {
  const TensorView& t = st.Get(name, shape);
  if (t.dtype != TensorDType::kF32 && reinterpret_cast<uintptr_t>(t.data) % 2 == 0) {
    Param p;
    p.half = reinterpret_cast<const uint16_t*>(t.data);
    p.bf16 = t.dtype == TensorDType::kBF16;
    p.n = size_t(t.numel());
    return p;
  }
  return Tensor(st, name, shape);
}

// Rows [begin, begin + count) of a row-major [rows][cols] parameter, without a copy.
Param Rows(const Param& whole, size_t begin, size_t count, size_t cols) {
  Param p = whole;
  if (whole.p) p.p = whole.p + begin * cols;
  if (whole.half) p.half = whole.half + begin * cols;
  p.n = count * cols;
  return p;
}

// Scratch buffers of one forward pass, sized once for the batch and reused by
// every block (allocating them per block made a tenth of the run page faults
// and memset).
struct Workspace {
  explicit Workspace(int threads) : team(threads) {}
  WorkerTeam team;  // splits every product and element-wise loop of the pass
  std::vector<float> y, q, k, v, att, hidden, scores;
  void Fit(size_t rows, int d, int mlp, int n) {
    for (auto* buffer : {&y, &q, &k, &v, &att}) buffer->resize(rows * size_t(d));
    hidden.resize(rows * size_t(mlp));
    scores.resize(size_t(team.size()) * n * n);
  }
};

// The pass runs OpenBLAS single-threaded and splits the work over its own
// team: each product by output columns, attention by (sequence, head), the
// element-wise loops by rows. Leaving the threading to OpenBLAS lost half the
// machine at these sizes (M = 197 rows): its workers spin between calls and
// fight the element-wise work for the cores. The previous OpenBLAS thread
// count is restored when the pass ends, so ClipModel passes must not run
// concurrently from several threads.
class SerialBlas {
 public:
  SerialBlas() : threads_(std::max(1, openblas_get_num_threads())) {
    if (threads_ > 1) openblas_set_num_threads(1);
  }
  ~SerialBlas() {
    if (threads_ > 1) openblas_set_num_threads(threads_);
  }
  SerialBlas(const SerialBlas&) = delete;
  SerialBlas& operator=(const SerialBlas&) = delete;
  int threads() const { return threads_; }  // OPENBLAS_NUM_THREADS: the team's size

 private:
  int threads_;
};

// The element-wise kernels are built twice, for AVX2+FMA and for the baseline,
// and the loader picks one for the CPU at hand (GCC function multi-versioning):
// the project stays portable while these loops, a fifth of a pass, run 8 wide.
// Not under ThreadSanitizer: the ifunc resolver runs while the program is being
// loaded, before TSan's runtime is set up, and crashes it; the baseline copy is used.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define OPENPLACE_MULTIVERSION __attribute__((target_clones("avx2,fma", "default")))
#else
#define OPENPLACE_MULTIVERSION
#endif

OPENPLACE_MULTIVERSION void AddBias(const float* bias, int rows, int cols, int stride, float* y) {
  for (int i = 0; i < rows; ++i) {
    float* row = y + size_t(i) * stride;
    for (int j = 0; j < cols; ++j) row[j] += bias[j];
  }
}

OPENPLACE_MULTIVERSION void AddInPlace(const float* y, size_t count, float* x) {
  for (size_t i = 0; i < count; ++i) x[i] += y[i];
}

// Y[n][out] = X[n][in] W^T + b (sgemm), the output columns split over the team.
// Float16 / bfloat16 weights are widened per part into a per-thread buffer
// first (a few milliseconds a pass against hundreds for the products).
void Apply(const Linear& l, const float* x, int n, float* y, WorkerTeam& team) {
  // Parts are multiples of 16 columns (the sgemm kernels' panel width).
  const size_t blocks = (size_t(l.out) + 15) / 16;
  team.Split(blocks, [&](size_t begin, size_t end) {
    const int first = int(begin * 16), cols = std::min(l.out, int(end * 16)) - first;
    const float* w = l.w.data() ? l.w.data() + size_t(first) * l.in : nullptr;
    thread_local std::vector<float> widened;
    if (!w) {
      widened.resize(size_t(cols) * l.in);
      l.w.Widen(size_t(first) * l.in, size_t(cols) * l.in, widened.data());
      w = widened.data();
    }
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, cols, l.in, 1.0f, x, l.in, w, l.in, 0.0f, y + first, l.out);
    if (!l.b.empty()) AddBias(l.b.data() + first, n, cols, l.out, y + first);
  });
}

// Two passes in float (mean, then centred variance): exact enough against the
// float32 references (1e-4) and vectorisable, unlike a double accumulator.
OPENPLACE_MULTIVERSION void LayerNorm(const Norm& norm, const float* x, int n, int d, double eps, float* y) {
  const float* w = norm.w.data();
  const float* b = norm.b.data();
  for (int i = 0; i < n; ++i) {
    const float* row = x + size_t(i) * d;
    float* out = y + size_t(i) * d;
    float sum = 0;
#pragma omp simd reduction(+ : sum)
    for (int j = 0; j < d; ++j) sum += row[j];
    const float mean = sum / float(d);
    float var = 0;
#pragma omp simd reduction(+ : var)
    for (int j = 0; j < d; ++j) var += (row[j] - mean) * (row[j] - mean);
    const float inv = float(1.0 / std::sqrt(double(var) / d + eps));
    for (int j = 0; j < d; ++j) out[j] = (row[j] - mean) * inv * w[j] + b[j];
  }
}

// exp(x) for float, written so that GCC vectorises the loops that call it
// (std::exp is a scalar libm call; softmax and quick_gelu spend most of their
// time there). Range reduction x = k ln2 + r with |r| <= ln2 / 2, a degree-6
// Taylor polynomial for e^r (relative error < 2e-7 on that interval), and 2^k
// built in the exponent bits. Inputs below -87 flush to 0, above 88 saturate.
__attribute__((always_inline)) inline float FastExp(float x) {  // inlined into each clone
  x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);            // not std::min/max: their references block vectorising
  // Round to nearest by adding and removing 1.5 * 2^23 (vectorises, unlike nearbyint).
  const float k = (x * 1.44269504f + 12582912.0f) - 12582912.0f;
  const float r = x - k * 0.693145751953125f - k * 1.428606765330187e-06f;  // ln2 split in two for accuracy
  float p = 1.0f / 720;
  p = p * r + 1.0f / 120;
  p = p * r + 1.0f / 24;
  p = p * r + 1.0f / 6;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  return p * std::bit_cast<float>((int32_t(k) + 127) << 23);
}

// Softmax of each row of scores[n][n] over its first `limit(i)` entries (all, or i + 1 when causal).
OPENPLACE_MULTIVERSION void SoftmaxRows(float* scores, int n, bool causal) {
  for (int i = 0; i < n; ++i) {
    float* row = scores + size_t(i) * n;
    const int limit = causal ? i + 1 : n;
    float top = -INFINITY;
    for (int j = 0; j < limit; ++j) top = std::max(top, row[j]);
    float total = 0;
#pragma omp simd reduction(+ : total)
    for (int j = 0; j < limit; ++j) {
      row[j] = FastExp(row[j] - top);
      total += row[j];
    }
    const float inv = 1.0f / total;
    for (int j = 0; j < limit; ++j) row[j] *= inv;
    for (int j = limit; j < n; ++j) row[j] = 0;
  }
}

OPENPLACE_MULTIVERSION void Activation(bool quick_gelu, size_t count, float* h) {
  if (quick_gelu) {
    for (size_t i = 0; i < count; ++i) h[i] = h[i] / (1.0f + FastExp(-1.702f * h[i]));
  } else {
    for (size_t i = 0; i < count; ++i) h[i] = 0.5f * h[i] * (1.0f + std::erf(h[i] * float(M_SQRT1_2)));
  }
}

// Attention of every (sequence, head) pair, the pairs split over the team;
// each slot has its own scores buffer.
void Attention(const ClipTowerConfig& cfg, bool causal, int batch, int n, Workspace& ws) {
  const int d = cfg.width, heads = cfg.heads, hd = d / heads;
  const float scale = 1.0f / std::sqrt(float(hd));
  const size_t pairs = size_t(batch) * heads, parts = size_t(ws.team.size());
  ws.team.Run([&](int slot) {
    float* scores = ws.scores.data() + size_t(slot) * n * n;
    for (size_t pair = pairs * slot / parts; pair < pairs * (slot + 1) / parts; ++pair) {
      const size_t offset = (pair / size_t(heads)) * n * d + (pair % size_t(heads)) * hd;
      // scores = Q_h K_h^T * scale (strided views into q and k).
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, n, hd, scale, ws.q.data() + offset, d,
                  ws.k.data() + offset, d, 0.0f, scores, n);
      SoftmaxRows(scores, n, causal);
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, hd, n, 1.0f, scores, n, ws.v.data() + offset, d, 0.0f,
                  ws.att.data() + offset, d);
    }
  });
}

// LayerNorm and x += y over rows split across the team.
void NormRows(const Norm& norm, const float* x, int rows, int d, double eps, float* y, WorkerTeam& team) {
  team.Split(size_t(rows), [&](size_t begin, size_t end) {
    LayerNorm(norm, x + begin * d, int(end - begin), d, eps, y + begin * d);
  });
}
void AddRows(const float* y, int rows, int d, float* x, WorkerTeam& team) {
  team.Split(size_t(rows),
             [&](size_t begin, size_t end) { AddInPlace(y + begin * d, (end - begin) * d, x + begin * d); });
}

// One pre-norm residual block on `batch` sequences of n tokens, x[batch * n][d],
// in place: x += attn(ln1(x)); x += mlp(ln2(x)). The linear layers run on all
// batch * n rows at once, so each weight matrix is packed once per batch.
void RunBlock(const Block& b, const ClipTowerConfig& cfg, bool causal, int batch, int n, float* x, Workspace& ws) {
  const int d = cfg.width, rows = batch * n;
  WorkerTeam& team = ws.team;
  NormRows(b.ln1, x, rows, d, cfg.eps, ws.y.data(), team);
  Apply(b.q, ws.y.data(), rows, ws.q.data(), team);
  Apply(b.k, ws.y.data(), rows, ws.k.data(), team);
  Apply(b.v, ws.y.data(), rows, ws.v.data(), team);
  Attention(cfg, causal, batch, n, ws);
  Apply(b.o, ws.att.data(), rows, ws.y.data(), team);
  AddRows(ws.y.data(), rows, d, x, team);
  NormRows(b.ln2, x, rows, d, cfg.eps, ws.y.data(), team);
  Apply(b.fc1, ws.y.data(), rows, ws.hidden.data(), team);
  team.Split(size_t(rows), [&](size_t begin, size_t end) {
    Activation(cfg.quick_gelu, (end - begin) * b.fc1.out, ws.hidden.data() + begin * b.fc1.out);
  });
  Apply(b.fc2, ws.hidden.data(), rows, ws.y.data(), team);
  AddRows(ws.y.data(), rows, d, x, team);
}

Linear LinearFrom(const SafeTensors& st, const std::string& w, const std::string& b, int out, int in) {
  Linear l;
  l.in = in;
  l.out = out;
  l.w = Matrix(st, w, {out, in});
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

void ClipModel::Param::Widen(size_t begin, size_t count, float* out) const {
  if (p) {
    std::copy(p + begin, p + begin + count, out);
  } else if (bf16) {
    BFloat16ToFloatArray(half + begin, count, out);
  } else {
    HalfToFloatArray(half + begin, count, out);
  }
}

namespace {

// The architecture a config or the tensor shapes give, within bounds that
// keep every size computation in range (a damaged config.json must not
// divide by zero or overflow the grid).
void CheckArchitecture(const ClipConfig& c, const std::string& where) {
  const auto in = [&](long long v, long long lo, long long hi, const char* what) {
    if (v < lo || v > hi) {
      throw FileError(where, std::string(what) + " is " + std::to_string(v) + ", outside [" + std::to_string(lo) +
                                 ", " + std::to_string(hi) + "]");
    }
  };
  in(c.patch, 1, 1024, "the patch size");
  in(c.image_size, c.patch, 8192, "the image size");
  in(c.image_size / c.patch, 1, 512, "the patch grid");
  for (const ClipTowerConfig* t : {&c.vision, &c.text}) {
    in(t->width, 1, 1 << 16, "a tower width");
    in(t->layers, 0, 1024, "a tower depth");
    in(t->heads, 1, t->width, "a head count");
    if (t->width % t->heads != 0)
      throw FileError(where, "the width " + std::to_string(t->width) + " is not divisible by " +
                                 std::to_string(t->heads) + " heads");
    in(t->mlp, 1, 1 << 20, "an MLP width");
  }
  in(c.context, 1, 1 << 16, "the text context");
  in(c.vocab, 1, 1 << 22, "the vocabulary size");
  in(c.projection, 1, 1 << 16, "the projection size");
}

// A tensor dimension read as an int, refused when it does not fit.
int ShapeDim(const TensorView& t, size_t axis, const std::string& name, const std::string& where) {
  if (axis >= t.shape.size()) throw FileError(where, name + " has too few dimensions");
  const auto v = t.shape[axis];
  if (v < 1 || v > (int64_t(1) << 24)) throw FileError(where, name + " has a dimension of " + std::to_string(v));
  return int(v);
}

// One tower's sizes from a Hugging Face vision_config or text_config.
ClipTowerConfig TowerConfigFromJson(const nlohmann::json& tower) {
  return {JsonIntegerAt<int>(tower, "hidden_size"),
          JsonIntegerAt<int>(tower, "num_hidden_layers"),
          JsonIntegerAt<int>(tower, "num_attention_heads"),
          JsonIntegerAt<int>(tower, "intermediate_size"),
          tower.value("hidden_act", "quick_gelu") == "quick_gelu",
          tower.value("layer_norm_eps", 1e-5)};
}

}  // namespace

void ClipModel::LoadHuggingFace(const SafeTensors& st, const std::filesystem::path& path, ClipModel& m) {
  namespace fs = std::filesystem;
  ClipConfig& c = m.config_;
  const fs::path config_path = fs::is_directory(path) ? path / "config.json" : fs::path();
  const std::string where = path.string();
  c.layout = "hf";
  if (config_path.empty() || !fs::exists(config_path))
    throw FileError(where, "a Hugging Face CLIP model needs its config.json");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(config_path));
    const auto& v = j.at("vision_config");
    const auto& t = j.at("text_config");
    c.vision = TowerConfigFromJson(v);
    c.text = TowerConfigFromJson(t);
    for (const auto* tower : {&v, &t}) {
      const std::string act = tower->value("hidden_act", "quick_gelu");
      if (act != "quick_gelu" && act != "gelu") throw FileError(config_path.string(), "unsupported hidden_act " + act);
    }
    c.image_size = JsonIntegerAt<int>(v, "image_size");
    c.patch = JsonIntegerAt<int>(v, "patch_size");
    c.context = JsonIntegerAt<int>(t, "max_position_embeddings");
    c.vocab = JsonIntegerAt<int>(t, "vocab_size");
    c.projection = JsonIntegerAt<int>(j, "projection_dim");
  } catch (const nlohmann::json::exception& e) {
    throw FileError(config_path.string(), std::string("bad CLIP config: ") + e.what());
  }
  CheckArchitecture(c, config_path.string());
  const int vw = c.vision.width, tw = c.text.width, grid = c.image_size / c.patch;
  m.patch_w_ = Tensor(st, "vision_model.embeddings.patch_embedding.weight", {vw, 3, c.patch, c.patch});
  m.class_embedding_ = Tensor(st, "vision_model.embeddings.class_embedding", {vw});
  m.vision_positions_ = Tensor(st, "vision_model.embeddings.position_embedding.weight", {grid * grid + 1, vw});
  m.pre_norm_ = NormFrom(st, "vision_model.pre_layrnorm", vw);
  m.post_norm_ = NormFrom(st, "vision_model.post_layernorm", vw);
  m.vision_projection_ = LinearFrom(st, "visual_projection.weight", "", c.projection, vw);
  m.token_embedding_ = Matrix(st, "text_model.embeddings.token_embedding.weight", {c.vocab, tw});
  m.text_positions_ = Tensor(st, "text_model.embeddings.position_embedding.weight", {c.context, tw});
  m.final_norm_ = NormFrom(st, "text_model.final_layer_norm", tw);
  m.text_projection_ = LinearFrom(st, "text_projection.weight", "", c.projection, tw);
  for (const auto& [tower, cfg, blocks] :
       {std::tuple{"vision_model", &c.vision, &m.vision_blocks_}, std::tuple{"text_model", &c.text, &m.text_blocks_}}) {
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
}

void ClipModel::LoadOpenAi(const SafeTensors& st, const std::string& where, ClipModel& m) {
  ClipConfig& c = m.config_;
  c.layout = "openai";
  // Shapes give the architecture (as CLIP's build_model does).
  const TensorView& conv = st.Get("visual.conv1.weight");
  if (conv.shape.size() != 4 || conv.shape[1] != 3)
    throw FileError(where, "visual.conv1.weight is not [width, 3, p, p]");
  const int vw = ShapeDim(conv, 0, "visual.conv1.weight", where);
  c.patch = ShapeDim(conv, 2, "visual.conv1.weight", where);
  const TensorView& vpos = st.Get("visual.positional_embedding");
  const int grid = int(std::lround(std::sqrt(double(ShapeDim(vpos, 0, "visual.positional_embedding", where) - 1))));
  c.image_size = grid * std::min(c.patch, 1 << 12);
  const TensorView& tok = st.Get("token_embedding.weight");
  c.vocab = ShapeDim(tok, 0, "token_embedding.weight", where);
  const int tw = ShapeDim(tok, 1, "token_embedding.weight", where);
  c.context = ShapeDim(st.Get("positional_embedding"), 0, "positional_embedding", where);
  c.projection = ShapeDim(st.Get("text_projection"), 1, "text_projection", where);
  c.long_clip = st.Find("positional_embedding_res") != nullptr;
  c.vision = {vw,  CountBlocks(st, "visual.transformer.resblocks.", ".ln_1.weight"), std::max(1, vw / 64), 4 * vw, true,
              1e-5};
  c.text = {tw, CountBlocks(st, "transformer.resblocks.", ".ln_1.weight"), std::max(1, tw / 64), 4 * tw, true, 1e-5};
  if (const TensorView* fc = st.Find("visual.transformer.resblocks.0.mlp.c_fc.weight"))
    c.vision.mlp = ShapeDim(*fc, 0, "visual mlp.c_fc.weight", where);
  if (const TensorView* fc = st.Find("transformer.resblocks.0.mlp.c_fc.weight"))
    c.text.mlp = ShapeDim(*fc, 0, "text mlp.c_fc.weight", where);
  CheckArchitecture(c, where);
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
  m.token_embedding_ = Matrix(st, "token_embedding.weight", {c.vocab, tw});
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
      const Param in_w = Matrix(st, p + "attn.in_proj_weight", {3 * d, d});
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
}

ClipModel ClipModel::Load(const std::filesystem::path& path) {
  ClipModel m;
  const SafeTensors st = SafeTensors::Open(path);
  const std::string where = path.string();
  if (st.Find("vision_model.embeddings.patch_embedding.weight")) {
    LoadHuggingFace(st, path, m);
  } else if (st.Find("visual.conv1.weight")) {
    LoadOpenAi(st, where, m);
  } else {
    throw FileError(where, "not a CLIP checkpoint (neither vision_model.* nor visual.conv1.weight)");
  }
  const ClipConfig& c = m.config_;
  if (c.vision.heads < 1 || c.vision.width % c.vision.heads || c.text.heads < 1 || c.text.width % c.text.heads) {
    throw FileError(where, "widths are not divisible by the head counts");
  }
  m.logit_scale_ = std::exp(double(st.Get("logit_scale").ToFloat().at(0)));
  m.weights_ = st;  // the Params point into these mappings
  return m;
}

Eigen::MatrixXf ClipModel::EncodeImages(const std::vector<std::vector<float>>& images) const {
  const ClipConfig& c = config_;
  const int s = c.image_size, p = c.patch, grid = s / p, vw = c.vision.width, n = grid * grid + 1;
  const int batch = int(images.size());
  Eigen::MatrixXf out(batch, c.projection);
  if (batch == 0) return out;
  SerialBlas blas;
  Workspace ws(blas.threads());
  std::vector<float> x(size_t(batch) * n * vw);
  Linear patch_embedding;  // the convolution with stride = kernel is a product on unfolded patches
  patch_embedding.w = patch_w_;
  patch_embedding.in = 3 * p * p;
  patch_embedding.out = vw;
  // Patch embedding as one product per image: patches [grid^2][3 p p] times W^T.
  std::vector<float> patches(size_t(grid) * grid * 3 * p * p);
  for (int b = 0; b < batch; ++b) {
    const std::vector<float>& pixels = images[size_t(b)];
    Require(pixels.size() == size_t(3) * s * s,
            "clip: an image must be 3 x " + std::to_string(s) + " x " + std::to_string(s));
    for (int gy = 0; gy < grid; ++gy) {
      for (int gx = 0; gx < grid; ++gx) {
        float* dst = patches.data() + (size_t(gy) * grid + gx) * 3 * p * p;
        for (int ch = 0; ch < 3; ++ch) {
          for (int y = 0; y < p; ++y) {
            for (int xx = 0; xx < p; ++xx) *dst++ = pixels[(size_t(ch) * s + gy * p + y) * s + gx * p + xx];
          }
        }
      }
    }
    float* seq = x.data() + size_t(b) * n * vw;
    std::copy(class_embedding_.data(), class_embedding_.data() + class_embedding_.size(), seq);
    Apply(patch_embedding, patches.data(), grid * grid, seq + vw, ws.team);
    AddInPlace(vision_positions_.data(), size_t(n) * vw, seq);
  }
  ws.Fit(size_t(batch) * n, vw, vision_blocks_.empty() ? vw : vision_blocks_[0].fc1.out, n);
  NormRows(pre_norm_, x.data(), batch * n, vw, c.vision.eps, ws.y.data(), ws.team);
  x.swap(ws.y);
  for (const Block& blk : vision_blocks_) RunBlock(blk, c.vision, false, batch, n, x.data(), ws);
  // Post-norm on each class token, then the projection of all of them at once.
  std::vector<float> pooled(size_t(batch) * vw), projected(size_t(batch) * c.projection);
  for (int b = 0; b < batch; ++b) {
    LayerNorm(post_norm_, x.data() + size_t(b) * n * vw, 1, vw, c.vision.eps, pooled.data() + size_t(b) * vw);
  }
  Apply(vision_projection_, pooled.data(), batch, projected.data(), ws.team);
  for (int b = 0; b < batch; ++b) {
    out.row(b) = Eigen::Map<const Eigen::RowVectorXf>(projected.data() + size_t(b) * c.projection, c.projection);
  }
  return out;
}

Eigen::MatrixXf ClipModel::EncodeTokenBatch(const std::vector<std::vector<int32_t>>& texts, bool full_context) const {
  const ClipConfig& c = config_;
  const int tw = c.text.width, batch = int(texts.size());
  Eigen::MatrixXf out(batch, c.projection);
  if (batch == 0) return out;
  // Pooling is at the end token, and the causal mask keeps every position from
  // seeing later ones: positions after the last end token of the batch cannot
  // change the result, so the pass stops there (exact, and 5-15x less work for
  // short instructions at context 77 or 248).
  std::vector<size_t> ends(size_t(batch), 0);
  int n = full_context ? c.context : 1;
  for (int b = 0; b < batch; ++b) {
    const std::vector<int32_t>& ids = texts[size_t(b)];
    Require(ids.size() == size_t(c.context), "clip: a text must be " + std::to_string(c.context) + " token ids");
    for (size_t i = 0; i < ids.size(); ++i) {
      Require(ids[i] >= 0 && ids[i] < c.vocab, "clip: token id out of range");
      if (ids[i] > ids[ends[size_t(b)]]) ends[size_t(b)] = i;
    }
    n = std::max(n, int(ends[size_t(b)]) + 1);
  }
  SerialBlas blas;
  Workspace ws(blas.threads());
  std::vector<float> x(size_t(batch) * n * tw);
  for (int b = 0; b < batch; ++b) {
    for (int i = 0; i < n; ++i) {
      // Long-CLIP: positions from 20 on use positional_embedding_res.
      const float* pos = (c.long_clip && i >= 20 ? text_positions_res_ : text_positions_).data() + size_t(i) * tw;
      float* dst = x.data() + (size_t(b) * n + i) * tw;
      token_embedding_.Widen(size_t(texts[size_t(b)][size_t(i)]) * tw, size_t(tw), dst);
      for (int j = 0; j < tw; ++j) dst[j] += pos[j];
    }
  }
  ws.Fit(size_t(batch) * n, tw, text_blocks_.empty() ? tw : text_blocks_[0].fc1.out, n);
  for (const Block& blk : text_blocks_) RunBlock(blk, c.text, true, batch, n, x.data(), ws);
  std::vector<float> pooled(size_t(batch) * tw), projected(size_t(batch) * c.projection);
  for (int b = 0; b < batch; ++b) {
    LayerNorm(final_norm_, x.data() + (size_t(b) * n + ends[size_t(b)]) * tw, 1, tw, c.text.eps,
              pooled.data() + size_t(b) * tw);
  }
  Apply(text_projection_, pooled.data(), batch, projected.data(), ws.team);
  for (int b = 0; b < batch; ++b) {
    out.row(b) = Eigen::Map<const Eigen::RowVectorXf>(projected.data() + size_t(b) * c.projection, c.projection);
  }
  return out;
}

Eigen::VectorXf ClipModel::EncodeImage(const std::vector<float>& pixels) const {
  return EncodeImages({pixels}).row(0).transpose();
}

Eigen::VectorXf ClipModel::EncodeTokens(const std::vector<int32_t>& ids) const {
  return EncodeTokenBatch({ids}).row(0).transpose();
}

}  // namespace openplace
