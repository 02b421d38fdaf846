#include "openplace/encode/clip_encoder.h"

#include <algorithm>
#include "openplace/util/parallel.h"

#include <cstring>
#include <sstream>

#include "openplace/encode/clip_preprocess.h"
#include "openplace/util/error.h"
#include "openplace/util/mapped_file.h"
#include "openplace/util/parallel.h"

namespace openplace {
namespace {

// 64-bit hash of the weight files (8 bytes at a time: ~5 GB/s).
uint64_t HashWeights(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".safetensors") files.push_back(e.path());
    }
  } else {
    files.push_back(dir);
  }
  std::sort(files.begin(), files.end());
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (const auto& f : files) {
    const MappedFile map(f);
    const std::string_view bytes = map.view();
    size_t i = 0;
    for (; i + 8 <= bytes.size(); i += 8) {
      uint64_t w;
      std::memcpy(&w, bytes.data() + i, 8);
      h = (h ^ w) * 0xFF51AFD7ED558CCDull;
      h ^= h >> 31;
    }
    for (; i < bytes.size(); ++i) h = (h ^ uint8_t(bytes[i])) * 0x100000001B3ull;
  }
  return h;
}

void Normalize(Eigen::VectorXf& v) {
  const float n = v.norm();
  if (n > 0) v /= n;
}

}  // namespace

ClipEncoder::ClipEncoder(const std::filesystem::path& model_dir) : model_(ClipModel::Load(model_dir)), dir_(model_dir) {
  const std::filesystem::path base = std::filesystem::is_directory(model_dir) ? model_dir : model_dir.parent_path();
  tokenizer_ = std::make_unique<ClipTokenizer>(base / "vocab.json", base / "merges.txt");
  std::ostringstream id;
  id << "clip/" << model_.config().layout << (model_.config().long_clip ? "-long" : "") << "/" << std::hex
     << HashWeights(model_dir);
  identity_ = id.str();
}

nlohmann::json ClipEncoder::Options() const {
  const ClipConfig& c = model_.config();
  return {{"model", dir_.string()},     {"layout", c.layout},         {"image_size", c.image_size},
          {"patch", c.patch},           {"context", c.context},       {"vision_width", c.vision.width},
          {"text_width", c.text.width}, {"projection", c.projection}, {"long_clip", c.long_clip}};
}

// Views and texts go through the towers in batches: a batch shares each
// weight matrix's packing and gives the products more rows (bench/clip_bench:
// 8 images cost 10 % less each than one at a time, 8 texts 20 %).
constexpr size_t kBatch = 8;

EmbeddingMatrix ClipEncoder::EncodeViews(const std::vector<const View*>& views) const {
  EmbeddingMatrix out(Eigen::Index(views.size()), Dimension());
  for (size_t first = 0; first < views.size(); first += kBatch) {
    const size_t count = std::min(kBatch, views.size() - first);
    std::vector<std::vector<float>> pixels(count);
    ParallelFor(count, 0,
                [&](size_t i) { pixels[i] = ClipPreprocess(views[first + i]->rgb, model_.config().image_size); });
    const Eigen::MatrixXf e = model_.EncodeImages(pixels);
    for (size_t i = 0; i < count; ++i) {
      Eigen::VectorXf row = e.row(Eigen::Index(i)).transpose();
      Normalize(row);
      out.row(Eigen::Index(first + i)) = row.transpose();
    }
  }
  return out;
}

EmbeddingMatrix ClipEncoder::EncodeTexts(const std::vector<std::string>& texts) const {
  EmbeddingMatrix out(Eigen::Index(texts.size()), Dimension());
  std::vector<std::vector<int32_t>> ids(texts.size());
  std::vector<size_t> length(texts.size()), order(texts.size());
  for (size_t i = 0; i < texts.size(); ++i) {
    ids[i] = tokenizer_->EncodeForModel(texts[i], model_.config().context);
    length[i] = size_t(std::max_element(ids[i].begin(), ids[i].end()) - ids[i].begin());  // the end token
    order[i] = i;
  }
  // Texts of similar length share a batch: the pass stops at the batch's last end token.
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return length[a] < length[b]; });
  for (size_t first = 0; first < order.size(); first += kBatch) {
    const size_t count = std::min(kBatch, order.size() - first);
    std::vector<std::vector<int32_t>> batch;
    for (size_t i = 0; i < count; ++i) batch.push_back(ids[order[first + i]]);
    const Eigen::MatrixXf e = model_.EncodeTokenBatch(batch);
    for (size_t i = 0; i < count; ++i) {
      Eigen::VectorXf row = e.row(Eigen::Index(i)).transpose();
      Normalize(row);
      out.row(Eigen::Index(order[first + i])) = row.transpose();
    }
  }
  return out;
}

}  // namespace openplace
