#pragma once
// Calibration of the Select stage on maps with ground-truth room types: the
// fits of the scores and the conformal tables of every method and coverage
// (docs/SELECTION.md). Files: calibration_file.h; queries: query.h.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "openplace/select/conformal.h"
#include "openplace/select/samples.h"
#include "openplace/select/scoring.h"

namespace openplace {

struct CalibrationOptions {
  ConformalMethod method = ConformalMethod::kAcp;  // what `query` uses by default (all are calibrated)
  Coverage coverage = Coverage::kAny;              // what `query` uses by default (both are calibrated)
  ScoringMode scoring = ScoringMode::kMixed;       // how room scores are made (CalibrateMaps)
  bool fusion_bias = true;                         // fit a per-type bias in the fusion of type evidence (CalibrateMaps)
  bool type_overlap = true;   // also fit the type overlap (FitTypeOverlap), kept when it lowers the validation NLL
  double val_fraction = 0.3;  // share of the buildings held out to fit scores and choose alpha* (Eq. 9)
  uint64_t seed = 1;          // the split, and u of randomised APS
  // What `query` uses by default (every kind is calibrated): tight, the sets
  // of Eq. (12) calibrated with the score they test (docs/SELECTION.md).
  SetKind sets = SetKind::kTight;
  double alpha_lo = 0.05, alpha_hi = 0.3;  // the range alpha* is searched in: a guarantee of at least 70 %
  // How sure the quantile is that the coverage holds on new instructions and
  // buildings (CoverageLowerBounds): q_hat is the smallest calibration score
  // whose coverage, less NormalQuantile(confidence) of its standard errors
  // clustered by instruction and building, reaches 1 - alpha. 0: Eq. (8)'s
  // plain quantile, which holds on average over calibrations but whose pairs
  // are far from independent (docs/SELECTION.md, "Confidence").
  double confidence = 0.9;
  double alpha_min = 0.01, alpha_max = 0.99, alpha_step = 0.01;  // the alpha grid of the tables
  // What rooms of each type typically hold, added to the type prototypes
  // (MakeTypePrototypes; CalibrateMaps); empty: names and instructions only.
  TypeObjects type_objects;
  // Their weight against the type name's unit vector (1: on the bank's
  // instructions, 4 folds, 0.5-3 all type better than none; bench/instruction_typing.py).
  double type_object_weight = 1.0;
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
  // Per score (same order): the instruction and building of its sample; empty
  // in files made before they were kept (the plain quantile then).
  std::vector<int> instructions, buildings;
  int instruction_count = 0, building_count = 0;  // distinct ones in the above (SetConfidence)
  // CoverageLowerBounds at the calibration's confidence; empty: the plain
  // quantile of Eq. (8). Derived from the above by SetConfidence, not stored.
  std::vector<double> lower_bounds;
  double confidence = 0;  // what lower_bounds were derived at (0: none, the plain quantile)
  std::vector<AlphaRow> table;
  double alpha_star = 0;  // Eq. (9) within [alpha_lo, alpha_hi]: the grid alpha with the largest validation IoU
  double alpha_best = 0;  // the same over the whole grid (query --alpha best)
  RapsParams raps;        // RAPS only: the penalty chosen on validation
  double QHat(double alpha) const {
    return lower_bounds.empty() ? ConformalQuantile(scores, alpha) : ConfidentQuantile(scores, lower_bounds, alpha);
  }
  // Sorts the samples by score (keeping each one's groups) and derives the
  // lower bounds at confidence `level` (0, or no groups: none).
  void SetConfidence(double level);
  const AlphaRow* Row(double alpha) const;  // the grid row nearest alpha
};

struct CoverageCalibration {
  MethodCalibration acp, raps, cp;
};

// The tables of one kind of set (SetKind). CP has no randomisation: its
// tables are the same in every kind, and only the conservative ones hold them.
struct SetCalibration {
  CoverageCalibration any, all;
  bool present = true;  // false: the file has no tables of this kind (an older file)
};

struct Calibration {
  EncoderRecord encoder;
  std::string typing = "views";  // BuildingMap::Typing() of the maps it was made from
  std::string shape_prior;       // their shape prior's identity
  ScoringParams scoring;
  CalibrationOptions options;
  int calibration_samples = 0, validation_samples = 0, skipped_samples = 0;
  int buildings = 0, validation_buildings = 0, instructions = 0;
  SetCalibration conservative;                    // Eq. (12): the room that crosses q_hat is kept
  SetCalibration randomized;                      // randomised APS (ACP and RAPS): coverage exact rather than at least
  SetCalibration tight;                           // Eq. (12)'s sets calibrated with the mass above the true room
  std::vector<std::string> fusion_types;          // the types the fusion bias is over
  TypeTexts type_texts;                           // what instructions are typed against; empty: the encoded type names
  std::vector<std::string> sources;               // the maps it was made from
  nlohmann::json fit = nlohmann::json::object();  // what the fits measured (NLL per scoring mode, ...)
  // The tables of a method, coverage and kind of set (CP: the same for every
  // kind). Throws Error when the file has no tables of that kind.
  const MethodCalibration& For(ConformalMethod method, Coverage coverage, SetKind kind) const;
  const MethodCalibration& For(ConformalMethod method, Coverage coverage) const {
    return For(method, coverage, options.sets);
  }
  const SetCalibration& Tables(SetKind kind) const;
  SetCalibration& Tables(SetKind kind);
  const MethodCalibration& For(ConformalMethod method) const { return For(method, options.coverage); }
};

// The conformal part on samples with scores: validation and calibration
// samples come from disjoint buildings (from disjoint samples when there is
// a single building). Every method is calibrated for both coverages and, ACP
// and RAPS, for every kind of set (conservative, randomised, tight).
Calibration Calibrate(const SampleSet& samples, const EncoderRecord& encoder, const CalibrationOptions& options);

// The whole calibration from maps with truth: the fusion of type evidence
// and the score temperatures are fitted on the validation buildings (by NLL),
// `maps` get that fusion, every sample is scored, then Calibrate.
Calibration CalibrateMaps(std::vector<BuildingMap>& maps, const std::vector<BuildingLayout>& truths,
                          const std::vector<Instruction>& instructions, const Encoder& encoder,
                          const CalibrationOptions& options);

}  // namespace openplace
