#pragma once
// The Lookup stage: per-room representative embeddings (k-means over the
// views), room-to-text similarity, room scores and open-vocabulary typing.
#include <cstdint>
#include <string>
#include <vector>

#include "openplace/encode/encoder.h"

namespace openplace {

struct KMeansOptions {
  int k = 3;  // clusters; capped by the number of (non-zero) views
  int max_iterations = 50;
  uint64_t seed = 1;  // k-means++ seeding is random; a fixed seed makes it repeatable
  void Check() const;
};

struct KMeansResult {
  EmbeddingMatrix centroids;    // k rows, each renormalised to unit length
  std::vector<int> assignment;  // cluster of each input row (-1 for all-zero rows)
  std::vector<int> nearest;     // per cluster, the input row closest to its centroid
  int iterations = 0;
};

// Spherical k-means (cosine distance) with k-means++ seeding. All-zero rows
// (views the encoder could not read) take part in nothing.
KMeansResult KMeans(const EmbeddingMatrix& rows, const KMeansOptions& options);

enum class Aggregation { kMax, kMean };

struct RoomEmbedding {
  int room_id = 0;
  int floor = 0;
  EmbeddingMatrix representatives;  // K rows (zero rows when no view was readable)
  int views = 0;                    // views rendered
  int informative_views = 0;        // views with a non-zero embedding
  bool informative() const { return informative_views > 0; }
};

// The representatives are the k-means centroids renormalised to unit length
// (not the nearest views): a centroid pools what several views saw.
RoomEmbedding EmbedRoom(int room_id, int floor, const EmbeddingMatrix& view_embeddings, const KMeansOptions& options);

// Cosine of the text with each representative, aggregated (max by default).
double RoomSimilarity(const RoomEmbedding& room, const Eigen::VectorXf& text, Aggregation aggregation);

// softmax(logit_scale * similarity) over the rooms; sums to 1. Ties keep
// equal scores.
std::vector<double> RoomScores(const std::vector<double>& similarities, double logit_scale);

struct RoomTypeVocabulary {
  std::vector<std::string> types;      // "kitchen", "bedroom", ...
  std::vector<std::string> templates;  // "{}" is replaced by the type; empty = the encoder's defaults
};

struct RoomTyping {
  std::vector<double> probabilities;  // per vocabulary type, sums to 1 (uniform when uninformative)
  int label = -1;                     // index of the most probable type; -1 when uninformative
};

// Scales every row to unit length; rows shorter than `min_norm` become zero.
void NormalizeRows(EmbeddingMatrix& rows, float min_norm = 1e-6f);

// What type embeddings are compared with: instructions (Encoder::EncodeTexts)
// or room views (Encoder::EncodeViewTexts, zero-shot room typing).
enum class TypeEmbeddingUse { kInstructions, kViews };
// Type text embeddings: the mean of the type's prompt embeddings, renormalised.
EmbeddingMatrix EncodeTypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                            TypeEmbeddingUse use = TypeEmbeddingUse::kInstructions);
// Types every room of a building. With `center`, a type's similarity to a
// room is taken relative to its mean over the building's informative rooms
// (when there are at least 3): what every room shares (walls, floor, ceiling)
// then favours no type, and a room is a kitchen when it is more kitchen-like
// than the building's other rooms.
std::vector<RoomTyping> TypeRooms(const std::vector<const RoomEmbedding*>& rooms,
                                  const EmbeddingMatrix& type_embeddings, double logit_scale, Aggregation aggregation,
                                  bool center);

Aggregation ParseAggregation(const std::string& name);  // "max" | "mean"; throws Error
std::string AggregationName(Aggregation aggregation);

}  // namespace openplace
