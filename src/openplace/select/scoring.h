#pragma once
// Room scores for an instruction (the input of the set methods), and the
// fits that make them calibrated probabilities (docs/SELECTION.md):
//
//   logit_r = direct_scale * cos(text, room_r)
//           + type_scale * log(sum_t P(t | instruction) Q(t | room_r) + eps)
//   Q(t | room_r) = P(t | room_r) + A(t) sum_s P(s | room_r) O[s][t]
//   f(X, room_r) = softmax_r(logit_r)
//   P(t | instruction) = softmax_t(instruction_scale * max_rows_of_t(row . text))
//
// The first term is the paper's direct similarity (its softmax temperature
// is fitted, not a constant); the second routes the instruction through room
// types, which carries the shape prior to rooms whose views show only walls.
// Q is the chance that the room is of type t, its own or as another type's
// room that also serves as one: O[s][t] (the type overlap) is how often a
// room typed s is also of type t in homes without a room of type t (the
// living room that is the dining room of a home without one), and
// A(t) = prod_r (1 - P(t | room_r)) the chance that this home has none.
// Without O (empty), Q = P.
#include <string>
#include <vector>

#include "openplace/detect/map.h"

namespace openplace {

enum class ScoringMode {
  kMixed,   // both terms (default)
  kDirect,  // the paper's: direct similarity only (type_scale = 0)
  kTypes,   // types only (direct_scale = 0)
};
ScoringMode ParseScoringMode(const std::string& name);  // "mixed" | "direct" | "types"; throws Error
std::string ScoringModeName(ScoringMode mode);

struct ScoringParams {
  ScoringMode mode = ScoringMode::kDirect;
  double direct_scale = 1.0;        // softmax temperature of the direct cosine
  double type_scale = 0.0;          // weight of the log type match
  double instruction_scale = 10.0;  // temperature of P(t | instruction)
  TypeFusion fusion;                // how P(t | room) is fused from shape and views
  // O[s][t] over the map's posterior types (FitTypeOverlap); empty: none.
  std::vector<std::vector<double>> type_overlap;
};

// O[s][t], s != t: in the buildings of truth_types[b][r] (the true types of
// room r of map b, first type first; empty when unmatched) that have no room
// whose first type is t, the share of the rooms whose first type is s that
// also have type t; over `types`. 0 on the diagonal and where fewer than
// `min_rooms` rooms were seen.
std::vector<std::vector<double>> FitTypeOverlap(const std::vector<std::vector<std::vector<std::string>>>& truth_types,
                                                const std::vector<std::string>& types, int min_rooms = 5);

// A(t) = prod_r (1 - P(t | room_r)) over the map's fused type probabilities.
std::vector<double> TypeAbsence(const BuildingMap& map);

// w[s] = P(s | instruction) + sum_t O[s][t] A(t) P(t | instruction), so that
// sum_t P(t | instruction) Q(t | room) = sum_s P(s | room) w[s]; P(s |
// instruction) itself when O is empty.
std::vector<double> TypeMatchWeights(const std::vector<double>& p_instruction,
                                     const std::vector<std::vector<double>>& type_overlap,
                                     const std::vector<double>& absence);

// What one instruction says about one map: the direct cosine per room (0 for
// rooms without readable views) and its cosine with each vocabulary type.
struct InstructionEvidence {
  std::vector<double> similarities;  // per room, layout order
  std::vector<double> type_cosines;  // per map vocabulary type
};
// What an instruction is compared with to say which room types it asks for:
// rows, each standing for one vocabulary type: unit-length type names, type
// prototypes or example instructions (then dot products are cosines), or
// the weights of a type classifier (type_classifier.h; then they are
// logits). An instruction's value for a type is its largest dot product
// with that type's rows (TypeCosines keeps the name).
struct TypeTexts {
  EmbeddingMatrix rows;
  std::vector<int> type;         // vocabulary index per row
  std::vector<int> instruction;  // the bank instruction a row is (-1: none), for leave-one-out
  // One row per type (type names or prototypes).
  static TypeTexts PerType(const EmbeddingMatrix& rows);
};
// Cosines per vocabulary type (`types` of them; -1 for a type without rows),
// ignoring the rows of instruction `exclude`.
std::vector<double> TypeCosines(const TypeTexts& texts, const Eigen::VectorXf& text, size_t types, int exclude = -1);
InstructionEvidence EvidenceFor(const BuildingMap& map, const Eigen::VectorXf& text, const TypeTexts& type_texts,
                                int exclude = -1);

// P(t | instruction) over map.posterior_types (0 for types outside the vocabulary).
std::vector<double> InstructionTypeProbabilities(const BuildingMap& map, const std::vector<double>& type_cosines,
                                                 double instruction_scale);

// f(X, room) for every room, summing to 1. Uses the map's fused
// type_probabilities (ApplyFusion with params.fusion first).
std::vector<double> ScoreRooms(const BuildingMap& map, const InstructionEvidence& evidence,
                               const ScoringParams& params);

// Fits the fusion weights (shape, views, a bias per type) by the negative
// log-likelihood of the rooms' true types (several true types: their summed
// probability). truth_types[b][r]: the true types of room r of map b (empty
// when unmatched, then unused).
// Without `fit_bias` the per-type biases stay 0 (the evidence alone decides).
TypeFusion FitTypeFusion(const std::vector<const BuildingMap*>& maps,
                         const std::vector<std::vector<std::vector<std::string>>>& truth_types, bool fit_bias = true);

struct ScoringSample {
  int building = 0;  // index into the maps
  InstructionEvidence evidence;
  std::vector<int> truth;  // rooms that fit
};
// Mean of -log(sum of f over the right rooms).
double ScoringNll(const std::vector<const BuildingMap*>& maps, const std::vector<ScoringSample>& samples,
                  const ScoringParams& params);
// Fits the scales of `mode` by that NLL on a grid (the maps' fusion must be
// `fusion`; the result keeps it and `type_overlap`).
ScoringParams FitScoring(const std::vector<const BuildingMap*>& maps, const std::vector<ScoringSample>& samples,
                         ScoringMode mode, const TypeFusion& fusion,
                         const std::vector<std::vector<double>>& type_overlap = {});

}  // namespace openplace
