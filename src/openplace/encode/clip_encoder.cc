#include "openplace/encode/clip_encoder.h"

#include <cstring>
#include <sstream>

#include "openplace/encode/clip_preprocess.h"
#include "openplace/util/error.h"
#include "openplace/util/mapped_file.h"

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
  return {{"model", dir_.string()}, {"layout", c.layout}, {"image_size", c.image_size}, {"patch", c.patch},
          {"context", c.context}, {"vision_width", c.vision.width}, {"text_width", c.text.width},
          {"projection", c.projection}, {"long_clip", c.long_clip}};
}

EmbeddingMatrix ClipEncoder::EncodeViews(const std::vector<const View*>& views) const {
  EmbeddingMatrix out(Eigen::Index(views.size()), Dimension());
  for (size_t i = 0; i < views.size(); ++i) {
    Eigen::VectorXf e = model_.EncodeImage(ClipPreprocess(views[i]->rgb, model_.config().image_size));
    Normalize(e);
    out.row(Eigen::Index(i)) = e.transpose();
  }
  return out;
}

EmbeddingMatrix ClipEncoder::EncodeTexts(const std::vector<std::string>& texts) const {
  EmbeddingMatrix out(Eigen::Index(texts.size()), Dimension());
  for (size_t i = 0; i < texts.size(); ++i) {
    Eigen::VectorXf e = model_.EncodeTokens(tokenizer_->EncodeForModel(texts[i], model_.config().context));
    Normalize(e);
    out.row(Eigen::Index(i)) = e.transpose();
  }
  return out;
}

}  // namespace openplace
