#pragma once
// Calibration of the Select stage on maps with ground-truth room types, and
// queries against a calibrated map (docs/SELECTION.md).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "openplace/detect/instructions.h"
#include "openplace/detect/map.h"
#include "openplace/select/conformal.h"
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
  std::vector<std::vector<double>> weights;  // per instruction, its weight in each type's sum
  EmbeddingMatrix Normalized() const;        // rows of unit length (zero rows stay zero)
  // The prototypes without instruction `index` (leave-one-out), normalised.
  EmbeddingMatrix Without(size_t index, const EmbeddingMatrix& instruction_embeddings) const;
};
TypePrototypes MakeTypePrototypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                                  const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded);
// The type names' embeddings and every bank instruction, each a row of each
// type it names: typing an instruction by its nearest example.
TypeTexts MakeTypeExamples(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                           const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded);

// The evidence of every instruction in every map (scores left empty). Maps
// must share the encoder's identity (Error otherwise). Type similarities are
// with `type_texts` when given (rows per vocabulary type), else with the
// prototypes without the instruction itself when `prototypes` is given, else
// with the encoded type names. `leave_one_out` skips the rows of `type_texts`
// that are the instruction itself.
SampleSet BuildSamples(const std::vector<const BuildingMap*>& maps, const std::vector<BuildingLayout>& truths,
                       const std::vector<Instruction>& instructions, const Encoder& encoder,
                       const TypeTexts* type_texts = nullptr, const TypePrototypes* prototypes = nullptr,
                       bool leave_one_out = false);
// Fills every sample's scores with ScoreRooms(params).
void ScoreSamples(SampleSet& set, const std::vector<const BuildingMap*>& maps, const ScoringParams& params);

struct CalibrationOptions {
  ConformalMethod method = ConformalMethod::kAcp;  // what `query` uses by default (all are calibrated)
  Coverage coverage = Coverage::kAny;              // what `query` uses by default (both are calibrated)
  ScoringMode scoring = ScoringMode::kMixed;       // how room scores are made (CalibrateMaps)
  bool fusion_bias = true;                         // fit a per-type bias in the fusion of type evidence (CalibrateMaps)
  double val_fraction = 0.3;               // share of the buildings held out to fit scores and choose alpha* (Eq. 9)
  uint64_t seed = 1;                       // the split, and u of randomised APS
  bool randomized = false;                 // randomised APS scores and sets
  double alpha_lo = 0.05, alpha_hi = 0.3;  // the range alpha* is searched in: a guarantee of at least 70 %
  double alpha_min = 0.01, alpha_max = 0.99, alpha_step = 0.01;  // the alpha grid of the tables
  void Check() const;
};

struct AlphaRow {
  double alpha = 0;
  double q_hat = 0;     // +infinity: the full set
  double coverage = 0;  // validation: fraction of samples covered
  double set_size = 0;  // validation: mean set size
  double iou = 0;       // validation: mean IoU of set and true set
};

struct MethodCalibration {
  std::vector<double> scores;  // calibration non-conformity scores, sorted
  std::vector<AlphaRow> table;
  double alpha_star = 0;  // Eq. (9) within [alpha_lo, alpha_hi]: the grid alpha with the largest validation IoU
  double alpha_best = 0;  // the same over the whole grid (query --alpha best)
  RapsParams raps;        // RAPS only: the penalty chosen on validation
  double QHat(double alpha) const { return ConformalQuantile(scores, alpha); }
  const AlphaRow* Row(double alpha) const;  // the grid row nearest alpha
};

struct CoverageCalibration {
  MethodCalibration acp, raps, cp;
};

struct Calibration {
  EncoderRecord encoder;
  std::string typing = "views";  // BuildingMap::Typing() of the maps it was made from
  std::string shape_prior;       // their shape prior's identity
  ScoringParams scoring;
  CalibrationOptions options;
  int calibration_samples = 0, validation_samples = 0, skipped_samples = 0;
  int buildings = 0, validation_buildings = 0, instructions = 0;
  CoverageCalibration any, all;
  std::vector<std::string> fusion_types;          // the types the fusion bias is over
  TypeTexts type_texts;                           // what instructions are typed against; empty: the encoded type names
  std::vector<std::string> sources;               // the maps it was made from
  nlohmann::json fit = nlohmann::json::object();  // what the fits measured (NLL per scoring mode, ...)
  const MethodCalibration& For(ConformalMethod method, Coverage coverage) const;
  const MethodCalibration& For(ConformalMethod method) const { return For(method, options.coverage); }
};

// Which buildings fit the scores and choose alpha* (true) and which give the
// conformal scores (false): a seeded shuffle, at least one of each when
// there are two or more buildings.
std::vector<bool> ValidationBuildings(int buildings, double val_fraction, uint64_t seed);

// The conformal part on samples with scores: validation and calibration
// samples come from disjoint buildings (from disjoint samples when there is
// a single building). Every method is calibrated for both coverages.
Calibration Calibrate(const SampleSet& samples, const EncoderRecord& encoder, const CalibrationOptions& options);

// The whole calibration from maps with truth: the fusion of type evidence
// and the score temperatures are fitted on the validation buildings (by NLL),
// `maps` get that fusion, every sample is scored, then Calibrate.
Calibration CalibrateMaps(std::vector<BuildingMap>& maps, const std::vector<BuildingLayout>& truths,
                          const std::vector<Instruction>& instructions, const Encoder& encoder,
                          const CalibrationOptions& options);

// calibration.json, atomically.
void WriteCalibration(const std::filesystem::path& path, const Calibration& calibration);
Calibration ReadCalibration(const std::filesystem::path& path);  // throws FileError

// The name of the shipped calibration for a map: the encoder's name, with
// "-shape" when its rooms are typed by shape alone ("lexical", "lexical-shape").
std::string CalibrationName(const BuildingMap& map);
// $OPENPLACE_DATA_DIR/calibration/<name>.json, else data/calibration/<name>.json
// beside the executable's parent directory, else in the source tree.
std::optional<std::filesystem::path> ShippedCalibration(const std::string& name);
// Throws FileError (naming `path`) when the calibration was made for maps
// typed another way, with another shape prior or another encoder.
void CheckCalibrationFits(const Calibration& calibration, const BuildingMap& map, const std::string& path);

struct QueryOptions {
  ConformalMethod method = ConformalMethod::kAcp;
  Coverage coverage = Coverage::kAny;
  std::optional<double> alpha;  // default: the calibration's alpha* for the method and coverage
  bool alpha_best = false;      // the unrestricted alpha* instead
  bool randomized = false;      // randomised ACP set
  uint64_t seed = 1;            // u of the randomised set
  void Check() const;
};

struct SelectedRoom {
  int id = 0, floor = 0;
  std::string type;
  double score = 0;
  Vec2 centroid{0, 0}, goal{0, 0};
};

struct QueryResult {
  std::string instruction;
  ConformalMethod method = ConformalMethod::kAcp;
  Coverage coverage = Coverage::kAny;
  double alpha = 0;
  double q_hat = 0;                 // +infinity: calibration too small for alpha, full set
  std::vector<SelectedRoom> rooms;  // the set, in score order
  std::vector<SelectedRoom> all;    // every room, in map order, with its score
  int calibration_samples = 0;
  bool informative = true;  // false when the instruction or the map told the encoder nothing
  std::string guarantee;    // one line a person can read
  // How the instruction was read: P(type | instruction) over the map's
  // posterior types, most likely first (empty when the scores do not go
  // through types, e.g. `--scoring direct` or no calibration).
  std::vector<std::pair<std::string, double>> instruction_types;
};

// Scores the map's rooms for the instruction and selects the set. Throws
// Error for an empty instruction, a map or calibration of another encoder
// identity, or a method other than top-1 without a calibration. The map's
// fusion should be the calibration's (ApplyFusion); a map with another is
// re-fused on a copy.
QueryResult Query(const BuildingMap& map, const Encoder& encoder, const Calibration* calibration,
                  const std::string& instruction, const QueryOptions& options);
// The same from an embedded instruction and what it is typed against (the
// calibration's type_texts, or TypeTexts::PerType(EncodeTypes(encoder,
// map.vocabulary))): no text encoding, for servers and benchmarks.
QueryResult QueryEmbedded(const BuildingMap& map, const Calibration* calibration, const std::string& instruction,
                          const Eigen::VectorXf& text, const TypeTexts& type_texts, const QueryOptions& options);

}  // namespace openplace
