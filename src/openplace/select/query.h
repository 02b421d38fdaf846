#pragma once
// Queries against a calibrated map: the room scores of an instruction and the
// set of the chosen method, with the guarantee a person reads (docs/SELECTION.md).
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "openplace/select/calibration.h"

namespace openplace {

struct QueryOptions {
  ConformalMethod method = ConformalMethod::kAcp;
  Coverage coverage = Coverage::kAny;
  std::optional<double> alpha;  // default: the calibration's alpha* for the method and coverage
  bool alpha_best = false;      // the unrestricted alpha* instead
  std::optional<SetKind> sets;  // the kind of ACP or RAPS set; unset: the calibration's default
  // The confidence of the threshold (CalibrationOptions::confidence; 0: the
  // plain quantile); unset: the calibration's. Needs a file that keeps each
  // score's instruction and building. alpha* stays the file's.
  std::optional<double> confidence;
  uint64_t seed = 1;  // u of the randomised set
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
  SetKind sets = SetKind::kConservative;                            // the kind of set (CP and top-1: conservative)
  bool randomized() const { return sets == SetKind::kRandomized; }  // a randomised APS set (ACP, RAPS)
  double q_hat = 0;                 // +infinity: calibration too small for alpha, full set
  std::vector<SelectedRoom> rooms;  // the set, in score order
  std::vector<SelectedRoom> all;    // every room, in map order, with its score
  int calibration_samples = 0;
  // The distinct instructions and buildings of those pairs (0: the file keeps
  // no groups), and the confidence the threshold was chosen at (0: the plain
  // conformal quantile).
  int calibration_instructions = 0, calibration_buildings = 0;
  double confidence = 0;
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
