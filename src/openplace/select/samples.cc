#include "openplace/select/samples.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/encode/lookup.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/io/layout.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

std::vector<std::vector<std::string>> RoomTruthTypes(const BuildingMap& map, const BuildingLayout& truth) {
  std::vector<std::vector<std::string>> types(map.layout.rooms.size());
  std::map<int, size_t> index;
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) index[map.layout.rooms[i].id] = i;
  for (const RoomMatch& m : MatchRooms(map.layout, truth, 0.5)) {
    const RoomInfo* t = truth.FindRoom(m.truth_id);
    types[index.at(m.pred_id)] = t->types.empty() ? std::vector<std::string>{t->type} : t->types;
  }
  return types;
}

MapsWithTruth ReadMapsWithTruth(const std::vector<std::filesystem::path>& maps,
                                const std::vector<std::filesystem::path>& truth) {
  Require(!maps.empty(), "give at least one map directory");
  Require(maps.size() == truth.size(), "give one truth file per map (" + std::to_string(maps.size()) + " maps, " +
                                           std::to_string(truth.size()) + " truth files)");
  MapsWithTruth out;
  for (size_t i = 0; i < maps.size(); ++i) {
    out.maps.push_back(ReadMap(maps[i]));
    if (out.maps.back().source.empty()) out.maps.back().source = maps[i].string();
    out.truths.push_back(ReadLayout(truth[i]));
  }
  return out;
}

std::vector<const BuildingMap*> MapsWithTruth::Pointers() const {
  std::vector<const BuildingMap*> ptrs;
  for (const auto& m : maps) ptrs.push_back(&m);
  return ptrs;
}

std::vector<double> RoomScoresForText(const BuildingMap& map, const Eigen::VectorXf& text) {
  return RoomScores(RoomSimilarities(map, text), map.encoder.logit_scale);
}

EmbeddingMatrix TypePrototypes::Normalized() const {
  EmbeddingMatrix out = sums;
  NormalizeRows(out, 0.0f);
  return out;
}

EmbeddingMatrix TypePrototypes::Without(size_t index, const EmbeddingMatrix& embedded) const {
  EmbeddingMatrix out = sums;
  for (Eigen::Index t = 0; t < out.rows(); ++t) {
    const double w = index < weights.size() ? weights[index][size_t(t)] : 0.0;
    if (w != 0) out.row(t) -= float(w) * embedded.row(Eigen::Index(index));
  }
  NormalizeRows(out);
  return out;
}

namespace {
// Adds weight * unit(sum of w_k * embedding(phrase_k)) to each type's row.
void AddTypeObjects(const Encoder& encoder, const RoomTypeVocabulary& vocabulary, const TypeObjects& objects,
                    double weight, EmbeddingMatrix& sums) {
  if (weight == 0) return;
  std::vector<std::string> phrases;
  std::vector<std::pair<size_t, double>> owner;  // (type row, weight) per phrase
  for (size_t t = 0; t < vocabulary.types.size(); ++t) {
    const auto it = objects.find(vocabulary.types[t]);
    if (it == objects.end()) continue;
    for (const auto& [phrase, w] : it->second) {
      phrases.push_back(phrase);
      owner.emplace_back(t, w);
    }
  }
  if (phrases.empty()) return;
  const EmbeddingMatrix embedded = encoder.EncodeTexts(phrases);
  EmbeddingMatrix per_type = EmbeddingMatrix::Zero(sums.rows(), sums.cols());
  for (size_t k = 0; k < phrases.size(); ++k) {
    per_type.row(Eigen::Index(owner[k].first)) += float(owner[k].second) * embedded.row(Eigen::Index(k));
  }
  NormalizeRows(per_type);
  sums += float(weight) * per_type;
}
}  // namespace

TypePrototypes MakeTypePrototypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                                  const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded,
                                  const TypeObjects& objects, double object_weight) {
  TypePrototypes p;
  p.sums = EncodeTypes(encoder, vocabulary);
  AddTypeObjects(encoder, vocabulary, objects, object_weight, p.sums);
  p.base = p.sums;
  p.weights.assign(instructions.size(), std::vector<double>(vocabulary.types.size(), 0.0));
  for (size_t q = 0; q < instructions.size(); ++q) {
    std::vector<size_t> named;
    for (size_t t = 0; t < vocabulary.types.size(); ++t) {
      const auto& wanted = instructions[q].room_types;
      if (std::find(wanted.begin(), wanted.end(), vocabulary.types[t]) != wanted.end()) named.push_back(t);
    }
    for (const size_t t : named) {
      p.weights[q][t] = 1.0 / double(named.size());
      p.sums.row(Eigen::Index(t)) += float(p.weights[q][t]) * embedded.row(Eigen::Index(q));
    }
  }
  return p;
}

TypeTexts MakeTypeExamples(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                           const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded) {
  TypeTexts t = TypeTexts::PerType(EncodeTypes(encoder, vocabulary));
  std::vector<std::pair<int, int>> extra;  // (instruction, type)
  for (size_t q = 0; q < instructions.size(); ++q) {
    if (embedded.row(Eigen::Index(q)).squaredNorm() == 0) continue;
    for (size_t v = 0; v < vocabulary.types.size(); ++v) {
      const auto& wanted = instructions[q].room_types;
      if (std::find(wanted.begin(), wanted.end(), vocabulary.types[v]) != wanted.end())
        extra.emplace_back(int(q), int(v));
    }
  }
  const Eigen::Index base = t.rows.rows();
  t.rows.conservativeResize(base + Eigen::Index(extra.size()), t.rows.cols());
  for (size_t i = 0; i < extra.size(); ++i) {
    t.rows.row(base + Eigen::Index(i)) = embedded.row(extra[i].first);
    t.type.push_back(extra[i].second);
    t.instruction.push_back(extra[i].first);
  }
  return t;
}

SampleSet BuildSamples(const std::vector<const BuildingMap*>& maps, const std::vector<BuildingLayout>& truths,
                       const std::vector<Instruction>& instructions, const Encoder& encoder,
                       const TypeTexts* given_type_texts, const TypePrototypes* prototypes, bool leave_one_out,
                       const std::vector<TypeTexts>* fold_texts) {
  Require(fold_texts == nullptr || !fold_texts->empty(), "calibrate: no fold classifiers");
  Require(maps.size() == truths.size(), "calibrate: give one truth file per map (" + std::to_string(maps.size()) +
                                            " maps, " + std::to_string(truths.size()) + " truth files)");
  std::vector<std::string> texts;
  for (const auto& i : instructions) texts.push_back(i.text);
  const EmbeddingMatrix embedded = encoder.EncodeTexts(texts);
  // Per instruction, the type embeddings it is compared with.
  std::vector<TypeTexts> without;
  if (!given_type_texts && prototypes) {
    for (size_t q = 0; q < instructions.size(); ++q)
      without.push_back(TypeTexts::PerType(prototypes->Without(q, embedded)));
  }
  SampleSet set;
  set.skipped_per_instruction.assign(instructions.size(), 0);
  for (size_t b = 0; b < maps.size(); ++b) {
    const BuildingMap& map = *maps[b];
    Require(map.encoder.identity == encoder.Identity(), "calibrate: map " + map.source + " was built with encoder " +
                                                            map.encoder.identity + ", not " + encoder.Identity());
    const TypeTexts names = given_type_texts || prototypes || fold_texts
                                ? TypeTexts()
                                : TypeTexts::PerType(EncodeTypes(encoder, map.vocabulary));
    const auto types = RoomTruthTypes(map, truths[b]);
    for (size_t q = 0; q < instructions.size(); ++q) {
      SelectionSample sample;
      sample.instruction = int(q);
      sample.building = int(b);
      for (size_t r = 0; r < types.size(); ++r) {
        for (const auto& t : types[r]) {
          const auto& wanted = instructions[q].room_types;
          if (std::find(wanted.begin(), wanted.end(), t) != wanted.end()) {
            sample.truth.push_back(int(r));
            break;
          }
        }
      }
      if (sample.truth.empty()) {
        ++set.skipped;
        ++set.skipped_per_instruction[q];
        continue;
      }
      const TypeTexts& type_texts = fold_texts         ? (*fold_texts)[q % fold_texts->size()]
                                    : given_type_texts ? *given_type_texts
                                    : prototypes       ? without[q]
                                                       : names;
      sample.evidence = EvidenceFor(map, embedded.row(Eigen::Index(q)).transpose(), type_texts,
                                    given_type_texts && leave_one_out ? int(q) : -1);
      set.samples.push_back(std::move(sample));
    }
  }
  return set;
}

void ScoreSamples(SampleSet& set, const std::vector<const BuildingMap*>& maps, const ScoringParams& params) {
  for (auto& s : set.samples) s.scores = ScoreRooms(*maps[size_t(s.building)], s.evidence, params);
}

std::vector<bool> ValidationBuildings(int buildings, double val_fraction, uint64_t seed) {
  std::vector<int> order(size_t(std::max(0, buildings)));
  for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
  Rng rng(seed);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
  size_t n_val = size_t(std::floor(val_fraction * double(order.size()) + 0.5));
  if (order.size() >= 2) n_val = std::clamp<size_t>(n_val, 1, order.size() - 1);
  std::vector<bool> validation(order.size(), false);
  for (size_t k = 0; k < n_val && k < order.size(); ++k) validation[size_t(order[k])] = true;
  return validation;
}

}  // namespace openplace
