#pragma once
// The Lookup stage's model boundary: anything that embeds room views and
// instructions into one space where cosine similarity means relevance.
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "openplace/io/view.h"

namespace openplace {

// One embedding per row, each row of unit length (or all zeros when the
// input carried nothing the encoder can read, such as an unlabelled view for
// the lexical encoder).
using EmbeddingMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class Encoder {
 public:
  virtual ~Encoder() = default;
  // The factory name ("lexical", "clip").
  virtual std::string Name() const = 0;
  // Model name plus a hash of its weights or data, e.g. "lexical/wordnet-3.0/3f2a...".
  // Embeddings made under different identities are not comparable.
  virtual std::string Identity() const = 0;
  virtual int Dimension() const = 0;
  // The temperature of the room softmax, softmax(logit_scale * cosine).
  virtual double DefaultLogitScale() const = 0;
  // Prompt templates for open-vocabulary room typing; "{}" stands for the type.
  virtual std::vector<std::string> DefaultPromptTemplates() const { return {"{}"}; }
  // The options that shaped the embeddings (recorded in map.json).
  virtual nlohmann::json Options() const { return nlohmann::json::object(); }
  // Batched; thread-safe.
  virtual EmbeddingMatrix EncodeViews(const std::vector<const View*>& views) const = 0;
  virtual EmbeddingMatrix EncodeTexts(const std::vector<std::string>& texts) const = 0;
  // Names of what a view may show (room types for zero-shot room typing),
  // embedded to be compared with views rather than with instructions. The
  // text tower for CLIP (the default); the lexical encoder embeds them as it
  // embeds a view's class names, so that a view's bag of concepts meets the
  // type name's bag rather than an instruction-like walk.
  virtual EmbeddingMatrix EncodeViewTexts(const std::vector<std::string>& texts) const { return EncodeTexts(texts); }
  // True when the encoder reads the views' label images (and so cannot say
  // anything about a view without labels).
  virtual bool NeedsLabels() const { return false; }
};

struct EncoderSpec {
  std::string name = "lexical";       // "lexical" (WordNet, no weights) or "clip" (issue 6)
  std::filesystem::path model;        // model directory for weight-based encoders
  std::filesystem::path wordnet_dir;  // lexical: empty = WordNet::DefaultDirectory()
  std::filesystem::path cache_dir;    // lexical: where its WordNet graph is cached; empty = not cached
};

// Throws Error for an unknown name and FileError for unreadable model data.
std::unique_ptr<Encoder> MakeEncoder(const EncoderSpec& spec);
std::vector<std::string> EncoderNames();

}  // namespace openplace
