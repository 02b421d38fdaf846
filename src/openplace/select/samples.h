#pragma once
// The samples of the Select stage's calibration: (instruction, building)
// pairs of maps with ground-truth room types, the evidence and scores of
// each, type prototypes, and the split of buildings (docs/SELECTION.md).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "openplace/detect/instructions.h"
#include "openplace/detect/map.h"
#include "openplace/select/scoring.h"

namespace openplace {

// One (instruction, building) pair: what the instruction says about the
// building's rooms, the room scores (ScoreRooms with the calibration's
// scoring) and the indices of the rooms that fit the instruction.
struct SelectionSample {
  int instruction = 0;  // index into the instruction list
  int building = 0;     // index into the maps
  InstructionEvidence evidence;
  std::vector<double> scores;
  std::vector<int> truth;
};

struct SampleSet {
  std::vector<SelectionSample> samples;
  int skipped = 0;  // pairs whose building has no room of a right type (not calibrated on)
  std::vector<int> skipped_per_instruction;
};

// Per map room, the types of the truth room it matches (IoU >= 0.5; empty
// when unmatched, so it is never a right room).
std::vector<std::vector<std::string>> RoomTruthTypes(const BuildingMap& map, const BuildingLayout& truth);

// Map directories with their truth files (one per map, same order); throws
// Error on a count mismatch and FileError on a bad file.
struct MapsWithTruth {
  std::vector<BuildingMap> maps;
  std::vector<BuildingLayout> truths;
  std::vector<const BuildingMap*> Pointers() const;
};
MapsWithTruth ReadMapsWithTruth(const std::vector<std::filesystem::path>& maps,
                                const std::vector<std::filesystem::path>& truth);

// softmax(logit_scale * cosine) over the map's rooms for one text embedding:
// the paper's direct scores at the encoder's default temperature.
std::vector<double> RoomScoresForText(const BuildingMap& map, const Eigen::VectorXf& text);

// Type prototypes for P(t | instruction): per vocabulary type, the sum of the
// type's prompt embedding and of the embeddings of the calibration
// instructions that name it (each weighted 1 / its number of types). Their
// cosine with an instruction is the text-to-type similarity; a type name
// alone says little about "I'm feeling hungry", the instructions that ask
// for a kitchen say more.
struct TypePrototypes {
  EmbeddingMatrix sums;                      // vocabulary types x dimension, not normalised
  EmbeddingMatrix base;                      // the same before the instructions: names (and objects)
  std::vector<std::vector<double>> weights;  // per instruction, its weight in each type's sum
  EmbeddingMatrix Normalized() const;        // rows of unit length (zero rows stay zero)
  // The prototypes without instruction `index` (leave-one-out), normalised.
  EmbeddingMatrix Without(size_t index, const EmbeddingMatrix& instruction_embeddings) const;
};
// What rooms of each type typically hold, as weighted phrases (type name ->
// {"stove", 1.0}, ...): world knowledge beside the type's name and its
// instructions, so that "where is my desk" finds the office although no bank
// instruction of the office says "desk".
using TypeObjects = std::map<std::string, std::vector<std::pair<std::string, double>>>;
// With `objects`, each type's sum also gets object_weight times the unit
// vector of its objects' weighted embeddings.
TypePrototypes MakeTypePrototypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                                  const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded,
                                  const TypeObjects& objects = {}, double object_weight = 1.0);
// The type names' embeddings and every bank instruction, each a row of each
// type it names: typing an instruction by its nearest example.
TypeTexts MakeTypeExamples(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                           const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded);

// The evidence of every instruction in every map (scores left empty). Maps
// must share the encoder's identity (Error otherwise). Type similarities are
// with `type_texts` when given (rows per vocabulary type), else with the
// prototypes without the instruction itself when `prototypes` is given, else
// with the encoded type names. `leave_one_out` skips the rows of `type_texts`
// that are the instruction itself. With `fold_texts`, instruction q is typed
// by (*fold_texts)[q mod its size] instead (CrossFitTypeClassifiers).
SampleSet BuildSamples(const std::vector<const BuildingMap*>& maps, const std::vector<BuildingLayout>& truths,
                       const std::vector<Instruction>& instructions, const Encoder& encoder,
                       const TypeTexts* type_texts = nullptr, const TypePrototypes* prototypes = nullptr,
                       bool leave_one_out = false, const std::vector<TypeTexts>* fold_texts = nullptr);
// Fills every sample's scores with ScoreRooms(params).
void ScoreSamples(SampleSet& set, const std::vector<const BuildingMap*>& maps, const ScoringParams& params);

// Which buildings fit the scores and choose alpha* (true) and which give the
// conformal scores (false): a seeded shuffle, at least one of each when
// there are two or more buildings.
std::vector<bool> ValidationBuildings(int buildings, double val_fraction, uint64_t seed);

}  // namespace openplace
