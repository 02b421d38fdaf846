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

namespace openplace {

// One (instruction, building) pair: the room scores of the Lookup stage and
// the indices of the rooms that fit the instruction.
struct SelectionSample {
  int instruction = 0;  // index into the instruction list
  int building = 0;     // index into the maps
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

// softmax(logit_scale * cosine) over the map's rooms for one text embedding.
std::vector<double> RoomScoresForText(const BuildingMap& map, const Eigen::VectorXf& text);

// Scores every instruction in every map. Maps must share the encoder's
// identity (Error otherwise).
SampleSet BuildSamples(const std::vector<const BuildingMap*>& maps, const std::vector<BuildingLayout>& truths,
                       const std::vector<Instruction>& instructions, const Encoder& encoder);

struct CalibrationOptions {
  ConformalMethod method = ConformalMethod::kAcp;  // what `query` uses by default (both are calibrated)
  Coverage coverage = Coverage::kAll;
  double val_fraction = 0.3;  // share of the samples held out to choose alpha* (Eq. 9)
  uint64_t seed = 1;          // the split, and u of randomised APS
  bool randomized = false;    // randomised APS scores and sets
  double alpha_min = 0.01, alpha_max = 0.99, alpha_step = 0.01;  // the alpha grid
  void Check() const;
};

struct AlphaRow {
  double alpha = 0;
  double q_hat = 0;        // +infinity: the full set
  double coverage = 0;     // validation: fraction of samples covered
  double set_size = 0;     // validation: mean set size
  double iou = 0;          // validation: mean IoU of set and true set
};

struct MethodCalibration {
  std::vector<double> scores;  // calibration non-conformity scores, sorted
  std::vector<AlphaRow> table;
  double alpha_star = 0;       // Eq. (9): the grid alpha with the largest validation IoU
  double QHat(double alpha) const { return ConformalQuantile(scores, alpha); }
  const AlphaRow* Row(double alpha) const;  // the grid row nearest alpha
};

struct Calibration {
  EncoderRecord encoder;
  CalibrationOptions options;
  int calibration_samples = 0, validation_samples = 0, skipped_samples = 0;
  int buildings = 0, instructions = 0;
  MethodCalibration acp, cp;
  std::vector<std::string> sources;  // the maps it was made from
  const MethodCalibration& For(ConformalMethod method) const;
};

Calibration Calibrate(const SampleSet& samples, const EncoderRecord& encoder, const CalibrationOptions& options);
// calibration.json, atomically.
void WriteCalibration(const std::filesystem::path& path, const Calibration& calibration);
Calibration ReadCalibration(const std::filesystem::path& path);  // throws FileError

// The calibration shipped for an encoder name: $OPENPLACE_DATA_DIR/calibration/<name>.json, else
// data/calibration/<name>.json beside the executable's parent directory, else in the source tree.
std::optional<std::filesystem::path> ShippedCalibration(const std::string& encoder_name);

struct QueryOptions {
  ConformalMethod method = ConformalMethod::kAcp;
  std::optional<double> alpha;  // default: the calibration's alpha* for the method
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
  double alpha = 0;
  double q_hat = 0;                 // +infinity: calibration too small for alpha, full set
  std::vector<SelectedRoom> rooms;  // the set, in score order
  std::vector<SelectedRoom> all;    // every room, in map order, with its score
  int calibration_samples = 0;
  bool informative = true;          // false when the instruction or the map told the encoder nothing
  std::string guarantee;            // one line a person can read
};

// Scores the map's rooms for the instruction and selects the set. Throws
// Error for an empty instruction, a map or calibration of another encoder
// identity, or a method other than top-1 without a calibration.
QueryResult Query(const BuildingMap& map, const Encoder& encoder, const Calibration* calibration,
                  const std::string& instruction, const QueryOptions& options);
// The same from an embedded instruction (for benchmarks: no text encoding).
QueryResult QueryEmbedded(const BuildingMap& map, const Calibration* calibration, const std::string& instruction,
                          const Eigen::VectorXf& text, const QueryOptions& options);

}  // namespace openplace
