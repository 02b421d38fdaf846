#pragma once
// `--encoder clip --model DIR`: the Encoder interface on a native CLIP model
// (clip_model.h), its tokenizer (vocab.json + merges.txt beside the weights)
// and CLIP's preprocessing. Identity: "clip/<layout>/<hash of the weight files>".
#include <filesystem>
#include <memory>
#include <string>

#include "openplace/encode/clip_model.h"
#include "openplace/encode/clip_tokenizer.h"
#include "openplace/encode/encoder.h"

namespace openplace {

class ClipEncoder final : public Encoder {
 public:
  // Throws FileError naming the missing or malformed file.
  explicit ClipEncoder(const std::filesystem::path& model_dir);

  std::string Name() const override { return "clip"; }
  std::string Identity() const override { return identity_; }
  int Dimension() const override { return model_.config().projection; }
  double DefaultLogitScale() const override { return model_.logit_scale(); }
  std::vector<std::string> DefaultPromptTemplates() const override { return {"a photo of a {}."}; }
  nlohmann::json Options() const override;
  EmbeddingMatrix EncodeViews(const std::vector<const View*>& views) const override;
  EmbeddingMatrix EncodeTexts(const std::vector<std::string>& texts) const override;

 private:
  ClipModel model_;
  std::unique_ptr<ClipTokenizer> tokenizer_;
  std::string identity_;
  std::filesystem::path dir_;
};

}  // namespace openplace
