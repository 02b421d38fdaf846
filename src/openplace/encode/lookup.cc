#include "openplace/encode/lookup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

void KMeansOptions::Check() const {
  Require(k >= 1 && k <= 1000, "k-means: k must be in [1, 1000]");
  Require(max_iterations >= 1, "k-means: max_iterations must be >= 1");
}

KMeansResult KMeans(const EmbeddingMatrix& rows, const KMeansOptions& options) {
  options.Check();
  KMeansResult result;
  const Eigen::Index dim = rows.cols();
  std::vector<Eigen::Index> usable;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (rows.row(r).squaredNorm() > 0) usable.push_back(r);
  }
  result.assignment.assign(size_t(rows.rows()), -1);
  const int k = std::min<int>(options.k, int(usable.size()));
  result.centroids = EmbeddingMatrix::Zero(std::max(k, 0), dim);
  if (k == 0) return result;

  // k-means++ seeding on the cosine distance 1 - <a, b> of unit rows.
  Rng rng(options.seed);
  std::vector<double> distance(usable.size(), std::numeric_limits<double>::infinity());
  std::vector<Eigen::Index> seeds;
  seeds.push_back(usable[rng.Index(usable.size())]);
  while (int(seeds.size()) < k) {
    double total = 0;
    for (size_t i = 0; i < usable.size(); ++i) {
      const double d = std::max(0.0, 1.0 - double(rows.row(usable[i]).dot(rows.row(seeds.back()))));
      distance[i] = std::min(distance[i], d * d);
      total += distance[i];
    }
    size_t pick = 0;
    if (total <= 0) {
      // All remaining rows coincide with a seed: take the first unused one.
      while (std::find(seeds.begin(), seeds.end(), usable[pick]) != seeds.end()) ++pick;
    } else {
      double target = rng.Uniform() * total;
      while (pick + 1 < usable.size() && (target -= distance[pick]) > 0) ++pick;
    }
    seeds.push_back(usable[pick]);
  }
  for (int c = 0; c < k; ++c) result.centroids.row(c) = rows.row(seeds[size_t(c)]);

  // Lloyd iterations: assign by the largest cosine, centroid = normalised mean.
  for (int it = 0; it < options.max_iterations; ++it) {
    result.iterations = it + 1;
    bool changed = false;
    for (const Eigen::Index r : usable) {
      int best = 0;
      float best_cos = -2;
      for (int c = 0; c < k; ++c) {
        const float cos = rows.row(r).dot(result.centroids.row(c));
        if (cos > best_cos) {  // strict: ties go to the lowest cluster index
          best_cos = cos;
          best = c;
        }
      }
      if (result.assignment[size_t(r)] != best) changed = true;
      result.assignment[size_t(r)] = best;
    }
    if (!changed && it > 0) break;
    EmbeddingMatrix sums = EmbeddingMatrix::Zero(k, dim);
    std::vector<int> counts(size_t(k), 0);
    for (const Eigen::Index r : usable) {
      sums.row(result.assignment[size_t(r)]) += rows.row(r);
      ++counts[size_t(result.assignment[size_t(r)])];
    }
    for (int c = 0; c < k; ++c) {
      if (counts[size_t(c)] == 0 || sums.row(c).norm() <= 0) continue;  // keep an emptied centroid where it was
      result.centroids.row(c) = sums.row(c) / sums.row(c).norm();
    }
  }
  result.nearest.assign(size_t(k), -1);
  std::vector<float> best(size_t(k), -2);
  for (const Eigen::Index r : usable) {
    const int c = result.assignment[size_t(r)];
    const float cos = rows.row(r).dot(result.centroids.row(c));
    if (cos > best[size_t(c)]) {
      best[size_t(c)] = cos;
      result.nearest[size_t(c)] = int(r);
    }
  }
  return result;
}

RoomEmbedding EmbedRoom(int room_id, int floor, const EmbeddingMatrix& view_embeddings, const KMeansOptions& options) {
  RoomEmbedding room;
  room.room_id = room_id;
  room.floor = floor;
  room.views = int(view_embeddings.rows());
  for (Eigen::Index r = 0; r < view_embeddings.rows(); ++r) {
    room.informative_views += view_embeddings.row(r).squaredNorm() > 0 ? 1 : 0;
  }
  if (room.informative_views == 0) {
    room.representatives = EmbeddingMatrix::Zero(1, view_embeddings.cols());
    return room;
  }
  room.representatives = KMeans(view_embeddings, options).centroids;
  return room;
}

double RoomSimilarity(const RoomEmbedding& room, const Eigen::VectorXf& text, Aggregation aggregation) {
  if (room.representatives.rows() == 0) return 0;
  Require(room.representatives.cols() == text.size(), "lookup: text and room embeddings differ in dimension");
  const Eigen::VectorXf cos = room.representatives * text;
  return aggregation == Aggregation::kMax ? double(cos.maxCoeff()) : double(cos.mean());
}

std::vector<double> RoomScores(const std::vector<double>& similarities, double logit_scale) {
  std::vector<double> scores(similarities.size(), 0);
  if (similarities.empty()) return scores;
  const double top = *std::max_element(similarities.begin(), similarities.end());
  double total = 0;
  for (size_t i = 0; i < similarities.size(); ++i) {
    scores[i] = std::exp(logit_scale * (similarities[i] - top));  // shifted for stability
    total += scores[i];
  }
  for (double& s : scores) s /= total;
  return scores;
}

void NormalizeRows(EmbeddingMatrix& rows, float min_norm) {
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    const float norm = rows.row(r).norm();
    if (norm > min_norm) {
      rows.row(r) /= norm;
    } else {
      rows.row(r).setZero();
    }
  }
}

EmbeddingMatrix EncodeTypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary, TypeEmbeddingUse use) {
  Require(!vocabulary.types.empty(), "room typing: the vocabulary is empty");
  const std::vector<std::string> templates =
      vocabulary.templates.empty() ? encoder.DefaultPromptTemplates() : vocabulary.templates;
  std::vector<std::string> prompts;
  for (const auto& type : vocabulary.types) {
    for (const auto& t : templates) {
      std::string prompt = t;
      const size_t at = prompt.find("{}");
      if (at == std::string::npos) {
        prompt += " " + type;
      } else {
        prompt.replace(at, 2, type);
      }
      prompts.push_back(prompt);
    }
  }
  const EmbeddingMatrix all =
      use == TypeEmbeddingUse::kViews ? encoder.EncodeViewTexts(prompts) : encoder.EncodeTexts(prompts);
  EmbeddingMatrix types = EmbeddingMatrix::Zero(Eigen::Index(vocabulary.types.size()), all.cols());
  for (size_t t = 0; t < vocabulary.types.size(); ++t) {
    for (size_t p = 0; p < templates.size(); ++p)
      types.row(Eigen::Index(t)) += all.row(Eigen::Index(t * templates.size() + p));
    const float norm = types.row(Eigen::Index(t)).norm();
    if (norm > 0) types.row(Eigen::Index(t)) /= norm;
  }
  return types;
}

std::vector<RoomTyping> TypeRooms(const std::vector<const RoomEmbedding*>& rooms,
                                  const EmbeddingMatrix& type_embeddings, double logit_scale, Aggregation aggregation,
                                  bool center) {
  const size_t n = size_t(type_embeddings.rows());
  std::vector<std::vector<double>> similarity(rooms.size(), std::vector<double>(n, 0));
  std::vector<double> mean(n, 0);
  int informative = 0;
  for (size_t r = 0; r < rooms.size(); ++r) {
    if (!rooms[r]->informative()) continue;
    ++informative;
    for (size_t t = 0; t < n; ++t) {
      similarity[r][t] = RoomSimilarity(*rooms[r], type_embeddings.row(Eigen::Index(t)).transpose(), aggregation);
      mean[t] += similarity[r][t];
    }
  }
  const bool centered = center && informative >= 3;
  // Standardised per type: (s - mean) / std over the building's rooms, so a
  // type whose similarity varies a lot from room to room (because a class
  // every room shows, such as the floor, mentions it) does not drown the
  // others. z-scores get their own temperature.
  std::vector<double> spread(n, 1);
  const double standardized_scale = 3.0;
  if (centered) {
    for (size_t t = 0; t < n; ++t) {
      mean[t] /= informative;
      double var = 0;
      for (size_t r = 0; r < rooms.size(); ++r) {
        if (rooms[r]->informative()) var += (similarity[r][t] - mean[t]) * (similarity[r][t] - mean[t]);
      }
      spread[t] = std::max(1e-9, std::sqrt(var / informative));
    }
  }
  std::vector<RoomTyping> out(rooms.size());
  for (size_t r = 0; r < rooms.size(); ++r) {
    if (!rooms[r]->informative()) {
      out[r].probabilities.assign(n, n ? 1.0 / double(n) : 0.0);
      continue;
    }
    if (centered) {
      for (size_t t = 0; t < n; ++t) similarity[r][t] = (similarity[r][t] - mean[t]) / spread[t];
    }
    out[r].probabilities = RoomScores(similarity[r], centered ? standardized_scale : logit_scale);
    out[r].label =
        int(std::max_element(out[r].probabilities.begin(), out[r].probabilities.end()) - out[r].probabilities.begin());
  }
  return out;
}

namespace {
constexpr EnumName<Aggregation> kAggregationNames[] = {{Aggregation::kMax, "max"}, {Aggregation::kMean, "mean"}};
}  // namespace

Aggregation ParseAggregation(const std::string& name) {
  return ParseEnumName<Aggregation>(kAggregationNames, name, "aggregation");
}

std::string AggregationName(Aggregation aggregation) {
  return std::string(NameOfEnum<Aggregation>(kAggregationNames, aggregation));
}

}  // namespace openplace
