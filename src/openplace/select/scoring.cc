#include "openplace/select/scoring.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "openplace/encode/lookup.h"
#include "openplace/select/temperature.h"
#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"
#include "openplace/util/softmax.h"

namespace openplace {

namespace {
constexpr double kTypeFloor = 1e-4;  // eps of the type term: a room of no matching type is unlikely, not impossible

double LogSumExp(const std::vector<double>& v) {
  double top = -std::numeric_limits<double>::infinity();
  for (const double x : v) top = std::max(top, x);
  if (!std::isfinite(top)) return top;
  double sum = 0;
  for (const double x : v) sum += std::exp(x - top);
  return top + std::log(sum);
}
}  // namespace

namespace {
constexpr EnumName<ScoringMode> kScoringModeNames[] = {
    {ScoringMode::kMixed, "mixed"}, {ScoringMode::kDirect, "direct"}, {ScoringMode::kTypes, "types"}};
}  // namespace

ScoringMode ParseScoringMode(const std::string& name) {
  return ParseEnumName<ScoringMode>(kScoringModeNames, name, "scoring");
}

std::string ScoringModeName(ScoringMode mode) { return std::string(NameOfEnum<ScoringMode>(kScoringModeNames, mode)); }

TypeTexts TypeTexts::PerType(const EmbeddingMatrix& rows) {
  TypeTexts t;
  t.rows = rows;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    t.type.push_back(int(r));
    t.instruction.push_back(-1);
  }
  return t;
}

std::vector<double> TypeCosines(const TypeTexts& texts, const Eigen::VectorXf& text, size_t types, int exclude) {
  Require(texts.type.size() == size_t(texts.rows.rows()) && texts.instruction.size() == texts.type.size(),
          "scoring: one type and instruction per type text");
  Require(texts.rows.rows() == 0 || texts.rows.cols() == text.size(),
          "scoring: text and type embeddings differ in dimension");
  std::vector<double> cosines(types, -1.0);
  for (Eigen::Index r = 0; r < texts.rows.rows(); ++r) {
    const int t = texts.type[size_t(r)];
    if (t < 0 || size_t(t) >= types || (exclude >= 0 && texts.instruction[size_t(r)] == exclude)) continue;
    cosines[size_t(t)] = std::max(cosines[size_t(t)], double(texts.rows.row(r).dot(text)));
  }
  return cosines;
}

InstructionEvidence EvidenceFor(const BuildingMap& map, const Eigen::VectorXf& text, const TypeTexts& type_texts,
                                int exclude) {
  InstructionEvidence e;
  e.similarities = RoomSimilarities(map, text);
  e.type_cosines = TypeCosines(type_texts, text, map.vocabulary.types.size(), exclude);
  return e;
}

std::vector<double> InstructionTypeProbabilities(const BuildingMap& map, const std::vector<double>& type_cosines,
                                                 double instruction_scale) {
  std::vector<double> over_vocab(type_cosines.size());
  for (size_t t = 0; t < type_cosines.size(); ++t) over_vocab[t] = instruction_scale * type_cosines[t];
  SoftmaxInPlace(over_vocab);
  std::vector<double> out(map.posterior_types.size(), 0.0);
  const auto& vocab = map.vocabulary.types;
  for (size_t t = 0; t < out.size(); ++t) {
    const auto it = std::find(vocab.begin(), vocab.end(), map.posterior_types[t]);
    if (it != vocab.end() && size_t(it - vocab.begin()) < over_vocab.size())
      out[t] = over_vocab[size_t(it - vocab.begin())];
  }
  return out;
}

std::vector<std::vector<double>> FitTypeOverlap(const std::vector<std::vector<std::vector<std::string>>>& truth_types,
                                                const std::vector<std::string>& types, int min_rooms) {
  const size_t n = types.size();
  std::vector<std::vector<double>> also(n, std::vector<double>(n, 0.0)), rooms = also;
  const auto index = [&](const std::string& t) {
    return size_t(std::find(types.begin(), types.end(), t) - types.begin());
  };
  for (const auto& building : truth_types) {
    std::vector<bool> has(n, false);  // a room of this first type
    for (const auto& room : building) {
      if (!room.empty() && index(room.front()) < n) has[index(room.front())] = true;
    }
    for (const auto& room : building) {
      if (room.empty() || index(room.front()) >= n) continue;
      const size_t s = index(room.front());
      for (size_t t = 0; t < n; ++t) {
        if (t == s || has[t]) continue;
        rooms[s][t] += 1;
        if (std::find(room.begin(), room.end(), types[t]) != room.end()) also[s][t] += 1;
      }
    }
  }
  std::vector<std::vector<double>> overlap(n, std::vector<double>(n, 0.0));
  for (size_t s = 0; s < n; ++s) {
    for (size_t t = 0; t < n; ++t) {
      if (rooms[s][t] >= min_rooms) overlap[s][t] = also[s][t] / rooms[s][t];
    }
  }
  return overlap;
}

std::vector<double> TypeAbsence(const BuildingMap& map) {
  std::vector<double> absence(map.posterior_types.size(), 1.0);
  for (const MapRoom& room : map.rooms) {
    for (size_t t = 0; t < absence.size() && t < room.type_probabilities.size(); ++t)
      absence[t] *= std::clamp(1.0 - room.type_probabilities[t], 0.0, 1.0);
  }
  return absence;
}

std::vector<double> TypeMatchWeights(const std::vector<double>& p_instruction,
                                     const std::vector<std::vector<double>>& type_overlap,
                                     const std::vector<double>& absence) {
  if (type_overlap.empty()) return p_instruction;
  const size_t n = p_instruction.size();
  Require(type_overlap.size() == n && absence.size() == n,
          "scoring: the type overlap is over other types than the map's");
  std::vector<double> w = p_instruction;
  for (size_t s = 0; s < n; ++s) {
    Require(type_overlap[s].size() == n, "scoring: the type overlap must be square");
    for (size_t t = 0; t < n; ++t) w[s] += type_overlap[s][t] * absence[t] * p_instruction[t];
  }
  return w;
}

namespace {

// The type term per room: log(sum_t P(t | instruction) Q(t | room) + eps).
std::vector<double> LogTypeMatch(const BuildingMap& map, const std::vector<double>& type_cosines,
                                 double instruction_scale, const std::vector<std::vector<double>>& type_overlap) {
  const std::vector<double> weights =
      TypeMatchWeights(InstructionTypeProbabilities(map, type_cosines, instruction_scale), type_overlap,
                       type_overlap.empty() ? std::vector<double>() : TypeAbsence(map));
  std::vector<double> out(map.rooms.size());
  for (size_t r = 0; r < out.size(); ++r) {
    const auto& p_room = map.rooms[r].type_probabilities;
    double match = 0;
    for (size_t t = 0; t < weights.size() && t < p_room.size(); ++t) match += weights[t] * p_room[t];
    out[r] = std::log(match + kTypeFloor);
  }
  return out;
}

}  // namespace

std::vector<double> ScoreRooms(const BuildingMap& map, const InstructionEvidence& evidence,
                               const ScoringParams& params) {
  const size_t n = map.rooms.size();
  Require(evidence.similarities.size() == n, "scoring: one similarity per room");
  std::vector<double> logit(n, 0.0);
  const std::vector<double> log_match =
      params.type_scale != 0 ? LogTypeMatch(map, evidence.type_cosines, params.instruction_scale, params.type_overlap)
                             : std::vector<double>();
  for (size_t r = 0; r < n; ++r) {
    logit[r] = params.direct_scale * evidence.similarities[r];
    if (params.type_scale != 0) logit[r] += params.type_scale * log_match[r];
  }
  SoftmaxInPlace(logit);
  return logit;
}

namespace {

struct FusionRow {
  // log P_shape, log P_view, log P_zero-shot per posterior type (0 when absent).
  std::vector<double> shape, view, zero_shot;
  double distinctness = 0;  // of the views, under the prototypes being fitted (0: the term is off)
  std::vector<bool> target;
  const MapRoom* room = nullptr;
  const BuildingMap* map = nullptr;
  bool views = false;
};

// Fits the shape weight, a view weight per type, (with `distinct`) a weight
// per type of the views' distinctness, (with `zero_shot`) a zero-shot weight
// per type, and the biases, for fixed view probabilities:
// convex, plain gradient descent with Adam steps and a small L2 pull of the
// biases toward 0. Returns the mean NLL.
double FitWeights(const std::vector<FusionRow>& rows, size_t k, bool fit_bias, bool zero_shot, bool distinct,
                  TypeFusion& fusion) {
  // theta = [shape weight, view weight per type, zero-shot weight per type, distinctness weight per type,
  //          bias per type].
  const double l2 = 1e-3;
  const size_t n = 1 + 4 * k, views = 1, shots = 1 + k, spreads = 1 + 2 * k, biases = 1 + 3 * k;
  std::vector<double> theta(n, 0.0), m(n, 0.0), v(n, 0.0);
  theta[0] = 1.0;
  for (size_t t = 0; t < k; ++t) theta[views + t] = 1.0;
  std::vector<bool> fitted(n, false);
  fitted[0] = true;
  for (size_t t = 0; t < k; ++t) {
    fitted[views + t] = true;
    fitted[shots + t] = zero_shot;
    fitted[spreads + t] = distinct;
    fitted[biases + t] = fit_bias;
  }
  const double rate = 0.02, beta1 = 0.9, beta2 = 0.999;
  std::vector<double> z(k), grad(n);
  double nll = 0;
  for (int it = 1; it <= 2000; ++it) {
    std::fill(grad.begin(), grad.end(), 0.0);
    nll = 0;
    for (const FusionRow& row : rows) {
      for (size_t t = 0; t < k; ++t) {
        z[t] = theta[0] * row.shape[t] + (theta[views + t] + theta[spreads + t] * row.distinctness) * row.view[t] +
               theta[shots + t] * row.zero_shot[t] + theta[biases + t];
      }
      std::vector<double> p = z;
      SoftmaxInPlace(p);
      double in_target = 0;
      for (size_t t = 0; t < k; ++t) in_target += row.target[t] ? p[t] : 0.0;
      nll -= std::log(std::max(1e-300, in_target));
      for (size_t t = 0; t < k; ++t) {
        const double q = row.target[t] ? p[t] / std::max(1e-300, in_target) : 0.0;
        const double d = p[t] - q;  // d loss / d z_t
        grad[0] += d * row.shape[t];
        grad[views + t] += d * row.view[t];
        grad[shots + t] += d * row.zero_shot[t];
        grad[spreads + t] += d * row.distinctness * row.view[t];
        grad[biases + t] += d;
      }
    }
    for (size_t j = 0; j < n; ++j) {
      if (!fitted[j]) continue;
      grad[j] /= double(rows.size());
      if (j >= biases) grad[j] += l2 * theta[j];
      m[j] = beta1 * m[j] + (1 - beta1) * grad[j];
      v[j] = beta2 * v[j] + (1 - beta2) * grad[j] * grad[j];
      const double mh = m[j] / (1 - std::pow(beta1, it)), vh = v[j] / (1 - std::pow(beta2, it));
      theta[j] -= rate * mh / (std::sqrt(vh) + 1e-8);
    }
    for (size_t j = 0; j < biases; ++j) theta[j] = std::max(0.0, theta[j]);  // evidence may be ignored, never inverted
  }
  fusion.shape_weight = theta[0];
  fusion.view_weights.assign(theta.begin() + long(views), theta.begin() + long(views + k));
  double mean_view = 0;
  for (const double w : fusion.view_weights) mean_view += w / double(k);
  fusion.view_weight = mean_view;  // for readers of the scalar
  fusion.zero_shot_weights.clear();
  if (zero_shot) fusion.zero_shot_weights.assign(theta.begin() + long(shots), theta.begin() + long(shots + k));
  fusion.distinct_weights.clear();
  if (distinct) fusion.distinct_weights.assign(theta.begin() + long(spreads), theta.begin() + long(spreads + k));
  fusion.bias.assign(theta.begin() + long(biases), theta.end());
  return nll / double(rows.size());
}

Eigen::RowVectorXf MeanRepresentative(const MapRoom& room) {
  Eigen::RowVectorXf mean = room.embedding.representatives.colwise().sum();
  const float norm = mean.norm();
  if (norm > 0) mean /= norm;
  return mean;
}

// The rooms with a true type, with their log P_shape and target mask.
std::vector<FusionRow> FusionRows(const std::vector<const BuildingMap*>& maps,
                                  const std::vector<std::vector<std::vector<std::string>>>& truth_types) {
  const std::vector<std::string>& types = maps.front()->posterior_types;
  const std::vector<std::string>& vocab = maps.front()->vocabulary.types;
  const size_t k = types.size();
  const auto other = std::find(types.begin(), types.end(), "other");
  std::vector<FusionRow> rows;
  for (size_t b = 0; b < maps.size(); ++b) {
    const BuildingMap& map = *maps[b];
    Require(map.posterior_types == types && map.vocabulary.types == vocab,
            "fusion: the maps type rooms over different types");
    for (size_t r = 0; r < map.rooms.size() && r < truth_types[b].size(); ++r) {
      FusionRow row;
      row.target.assign(k, false);
      bool any = false;
      for (const auto& t : truth_types[b][r]) {
        const auto it = std::find(types.begin(), types.end(), t);
        const size_t idx =
            it != types.end() ? size_t(it - types.begin()) : (other != types.end() ? size_t(other - types.begin()) : k);
        if (idx < k) row.target[idx] = any = true;
      }
      if (!any) continue;
      const MapRoom& room = map.rooms[r];
      row.shape.assign(k, 0.0);
      row.view.assign(k, 0.0);
      row.zero_shot.assign(k, 0.0);
      if (room.has_shape()) {
        for (size_t t = 0; t < k; ++t) row.shape[t] = std::log(std::max(1e-12, room.shape_probabilities[t]));
      }
      row.room = &room;
      row.map = &map;
      row.views = room.embedding.informative() && !room.view_probabilities.empty();
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

// View prototypes: per vocabulary type, up to `max_clusters` clusters of the
// mean representatives of its rooms (spherical k-means, at least
// `kRoomsPerPrototype` rooms each), each prototype the normalised weighted sum
// of its cluster; and per room with views, its cosines with the prototypes
// without itself (empty for rooms without views).
constexpr size_t kRoomsPerPrototype = 6;

struct ViewPrototypes {
  EmbeddingMatrix prototypes;
  std::vector<int> prototype_types;
  std::vector<std::vector<double>> leave_one_out_cosines;
  size_t rooms_with_views = 0;
};

ViewPrototypes MakeViewPrototypes(const std::vector<FusionRow>& rows, const BuildingMap& map, size_t max_clusters) {
  const auto& types = map.posterior_types;
  const auto& vocab = map.vocabulary.types;
  const Eigen::Index dim = map.encoder.dimension;
  std::vector<Eigen::RowVectorXf> means(rows.size());
  // The weight of room i in vocabulary type v (1 / its number of named types), and its prototype row there.
  std::vector<std::vector<double>> weight(rows.size(), std::vector<double>(vocab.size(), 0.0));
  std::vector<std::vector<int>> member(rows.size(), std::vector<int>(vocab.size(), -1));
  ViewPrototypes out;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].views) continue;
    ++out.rooms_with_views;
    means[i] = MeanRepresentative(*rows[i].room);
    std::vector<size_t> named;
    for (size_t v = 0; v < vocab.size(); ++v) {
      const auto it = std::find(types.begin(), types.end(), vocab[v]);
      if (it != types.end() && rows[i].target[size_t(it - types.begin())]) named.push_back(v);
    }
    for (const size_t v : named) weight[i][v] = 1.0 / double(named.size());
  }
  std::vector<Eigen::RowVectorXf> sums;
  for (size_t v = 0; v < vocab.size(); ++v) {
    std::vector<size_t> of_type;
    for (size_t i = 0; i < rows.size(); ++i) {
      if (weight[i][v] > 0) of_type.push_back(i);
    }
    const size_t clusters = std::max<size_t>(1, std::min(max_clusters, of_type.size() / kRoomsPerPrototype));
    std::vector<int> cluster(of_type.size(), 0);
    if (clusters > 1) {
      EmbeddingMatrix points(Eigen::Index(of_type.size()), dim);
      for (size_t j = 0; j < of_type.size(); ++j) points.row(Eigen::Index(j)) = means[of_type[j]];
      KMeansOptions options;
      options.k = int(clusters);
      cluster = KMeans(points, options).assignment;
    }
    const size_t first = sums.size();
    int used = 0;
    for (const int c : cluster) used = std::max(used, c + 1);
    for (int c = 0; c < std::max(1, used); ++c) {
      sums.push_back(Eigen::RowVectorXf::Zero(dim));
      out.prototype_types.push_back(int(v));
    }
    for (size_t j = 0; j < of_type.size(); ++j) {
      const size_t i = of_type[j], row = first + size_t(std::max(0, cluster[j]));
      member[i][v] = int(row);
      sums[row] += float(weight[i][v]) * means[i];
    }
  }
  out.prototypes = EmbeddingMatrix::Zero(Eigen::Index(sums.size()), dim);
  for (size_t row = 0; row < sums.size(); ++row) out.prototypes.row(Eigen::Index(row)) = sums[row];
  NormalizeRows(out.prototypes);
  out.leave_one_out_cosines.resize(rows.size());
  TypeFusion fusion;
  fusion.view_prototype_types = out.prototype_types;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].views) continue;
    std::vector<double> cosines = ViewPrototypeCosines(*rows[i].room, out.prototypes);
    for (size_t v = 0; v < vocab.size(); ++v) {
      if (member[i][v] < 0) continue;
      Eigen::RowVectorXf without = sums[size_t(member[i][v])] - float(weight[i][v]) * means[i];
      const float norm = without.norm();
      if (norm > 1e-6f)
        without /= norm;
      else
        without.setZero();
      double best = -1;
      for (Eigen::Index k = 0; k < rows[i].room->embedding.representatives.rows(); ++k) {
        best = std::max(best, double(rows[i].room->embedding.representatives.row(k).dot(without)));
      }
      cosines[size_t(member[i][v])] = best;
    }
    out.leave_one_out_cosines[i] = std::move(cosines);
  }
  return out;
}

}  // namespace

TypeFusion FitTypeFusion(const std::vector<const BuildingMap*>& maps,
                         const std::vector<std::vector<std::vector<std::string>>>& truth_types, bool fit_bias) {
  Require(maps.size() == truth_types.size(), "fusion: one truth list per map");
  Require(!maps.empty(), "fusion: no maps");
  const BuildingMap& first = *maps.front();
  const size_t k = first.posterior_types.size(), vocab = first.vocabulary.types.size();
  std::vector<FusionRow> rows = FusionRows(maps, truth_types);
  TypeFusion best;
  best.bias.assign(k, 0.0);
  if (rows.empty()) return best;
  double best_nll = std::numeric_limits<double>::infinity();
  const auto consider = [&](TypeFusion& candidate, bool zero_shot, bool distinct) {
    const double nll = FitWeights(rows, k, fit_bias, zero_shot, distinct, candidate);
    if (nll < best_nll - 1e-9) {
      best_nll = nll;
      best = candidate;
    }
  };
  size_t rooms_with_views = 0;
  for (const FusionRow& row : rows) rooms_with_views += row.views ? 1 : 0;
  for (const bool centered : {false, true}) {
    for (FusionRow& row : rows) {
      if (row.views) row.zero_shot = ViewLogEvidence(first, row.room->view_probabilities, centered);
    }
    // The zero-shot view typing of the build alone.
    {
      TypeFusion candidate;
      candidate.centered_views = centered;
      for (FusionRow& row : rows) row.view = row.zero_shot, row.distinctness = 0;
      consider(candidate, false, false);
    }
    // Prototypes (one or several per type) at several temperatures, with and
    // without the zero-shot typing beside them and the distinctness term.
    // Their cosines leave the room itself out, so the fit does not reward a
    // room for matching itself.
    if (rooms_with_views < 10) continue;
    for (const size_t clusters : {1, 2, 3, 4}) {
      const ViewPrototypes views = MakeViewPrototypes(rows, first, clusters);
      if (clusters > 1 && views.prototypes.rows() == Eigen::Index(vocab)) break;  // no type has enough rooms to split
      for (const double scale : {4.0, 7.0, 10.0, 15.0, 20.0, 30.0, 45.0}) {
        for (size_t i = 0; i < rows.size(); ++i) {
          FusionRow& row = rows[i];
          std::fill(row.view.begin(), row.view.end(), 0.0);
          if (!row.views) continue;
          std::vector<double> p = TypePrototypeCosines(views.leave_one_out_cosines[i], views.prototype_types, vocab);
          row.distinctness = ViewDistinctness(p);
          for (double& c : p) c *= scale;
          SoftmaxInPlace(p);
          row.view = ViewLogEvidence(first, p, centered);
        }
        for (const bool zero_shot : {false, true}) {
          for (const bool distinct : {false, true}) {
            TypeFusion candidate;
            candidate.centered_views = centered;
            candidate.view_scale = scale;
            candidate.view_prototypes = views.prototypes;
            candidate.view_prototype_types = views.prototype_types;
            consider(candidate, zero_shot, distinct);
          }
        }
      }
    }
  }
  return best;
}

namespace {

// The NLL of every sample for one set of scales, with the per-room log type
// match precomputed for the instruction temperature.
double NllWith(const std::vector<const BuildingMap*>& maps, const std::vector<ScoringSample>& samples,
               const std::vector<std::vector<double>>& log_match, double direct_scale, double type_scale) {
  double total = 0;
  std::vector<double> logit;
  for (size_t s = 0; s < samples.size(); ++s) {
    const ScoringSample& sample = samples[s];
    const size_t n = maps[size_t(sample.building)]->rooms.size();
    logit.resize(n);
    for (size_t r = 0; r < n; ++r) {
      logit[r] =
          direct_scale * sample.evidence.similarities[r] + (type_scale != 0 ? type_scale * log_match[s][r] : 0.0);
    }
    const double all = LogSumExp(logit);
    double right = -std::numeric_limits<double>::infinity();
    for (const int t : sample.truth) {
      const double x = logit[size_t(t)];
      right = std::max(right, x) + std::log1p(std::exp(-std::abs(right - x)));
    }
    total += all - right;
  }
  return samples.empty() ? 0.0 : total / double(samples.size());
}

std::vector<std::vector<double>> LogMatch(const std::vector<const BuildingMap*>& maps,
                                          const std::vector<ScoringSample>& samples, double instruction_scale,
                                          const std::vector<std::vector<double>>& type_overlap) {
  std::vector<std::vector<double>> out(samples.size());
  for (size_t s = 0; s < samples.size(); ++s) {
    const BuildingMap& map = *maps[size_t(samples[s].building)];
    out[s] = LogTypeMatch(map, samples[s].evidence.type_cosines, instruction_scale, type_overlap);
  }
  return out;
}

}  // namespace

double ScoringNll(const std::vector<const BuildingMap*>& maps, const std::vector<ScoringSample>& samples,
                  const ScoringParams& params) {
  const auto log_match = params.type_scale != 0 ? LogMatch(maps, samples, params.instruction_scale, params.type_overlap)
                                                : std::vector<std::vector<double>>(samples.size());
  return NllWith(maps, samples, log_match, params.direct_scale, params.type_scale);
}

ScoringParams FitScoring(const std::vector<const BuildingMap*>& maps, const std::vector<ScoringSample>& samples,
                         ScoringMode mode, const TypeFusion& fusion,
                         const std::vector<std::vector<double>>& type_overlap) {
  Require(!samples.empty(), "scoring: no samples to fit on");
  for (const auto& s : samples) {
    Require(s.building >= 0 && size_t(s.building) < maps.size(), "scoring: a sample's building is out of range");
    Require(!s.truth.empty(), "scoring: a sample has no right room");
  }
  ScoringParams best;
  best.mode = mode;
  best.fusion = fusion;
  best.type_overlap = type_overlap;
  const std::vector<double> direct_grid = {0, 1, 2, 3, 5, 7, 10, 14, 20, 28, 40, 56, 80, 110, 150, 200};
  const std::vector<double> type_grid = {0, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 2, 2.5, 3, 4, 5};
  // Below 1 for the logistic typing, whose logits are already scaled.
  const std::vector<double> instruction_grid = {0.25, 0.35, 0.5, 0.7, 1, 1.4, 2, 3, 5, 7, 10, 14, 20, 28, 40, 60, 100};
  double best_nll = std::numeric_limits<double>::infinity();
  const auto consider = [&](double d, double t, double tau, double nll) {
    if (nll < best_nll - 1e-12) {
      best_nll = nll;
      best.direct_scale = d;
      best.type_scale = t;
      best.instruction_scale = tau;
    }
  };
  if (mode == ScoringMode::kDirect) {
    // The paper's scores: only the softmax temperature to fit.
    std::vector<std::vector<double>> similarities;
    std::vector<std::vector<int>> right;
    for (const auto& s : samples) {
      similarities.push_back(s.evidence.similarities);
      right.push_back(s.truth);
    }
    best.direct_scale = FitLogitScale(similarities, right, 0.01, 1000);
    best.type_scale = 0;
    return best;
  }
  for (const double tau : instruction_grid) {
    const auto log_match = LogMatch(maps, samples, tau, type_overlap);
    for (const double t : type_grid) {
      if (t == 0) continue;
      if (mode == ScoringMode::kTypes) {
        consider(0, t, tau, NllWith(maps, samples, log_match, 0, t));
        continue;
      }
      for (const double d : direct_grid) consider(d, t, tau, NllWith(maps, samples, log_match, d, t));
    }
  }
  return best;
}

}  // namespace openplace
