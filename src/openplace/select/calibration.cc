#include "openplace/select/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <utility>

#include "openplace/select/calibration_file.h"
#include "openplace/select/type_classifier.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

using json = nlohmann::json;

void CalibrationOptions::Check() const {
  Require(val_fraction > 0 && val_fraction < 1, "calibrate: the validation fraction must be in (0, 1)");
  Require(alpha_min > 0 && alpha_max < 1 && alpha_min <= alpha_max && alpha_step > 0,
          "calibrate: the alpha grid must lie in (0, 1)");
  Require(alpha_lo >= alpha_min - 1e-9 && alpha_hi <= alpha_max + 1e-9 && alpha_lo <= alpha_hi,
          "calibrate: the alpha range must lie within the alpha grid (0.01 to 0.99) with LO <= HI");
  Require(method != ConformalMethod::kTop1, "calibrate: top-1 needs no calibration (use acp, raps or cp)");
  Require(IsConfidence(confidence), "calibrate: the confidence must be 0 (the plain quantile) or in [0.5, 1)");
  Require(std::isfinite(type_object_weight) && type_object_weight >= 0,
          "calibrate: the type-object weight must be finite and not negative");
  for (const auto& [type, objects] : type_objects) {
    for (const auto& [phrase, weight] : objects) {
      Require(!phrase.empty() && std::isfinite(weight) && weight >= 0,
              "calibrate: the objects of '" + type + "' need names and weights of at least 0");
    }
  }
}

void MethodCalibration::SetConfidence(double level) {
  lower_bounds.clear();
  confidence = 0;
  instruction_count = building_count = 0;
  const bool grouped = !instructions.empty();
  Require(!grouped || (instructions.size() == scores.size() && buildings.size() == scores.size()),
          "calibration: one instruction and one building per calibration score");
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  const auto permute = [&](auto& v) {
    auto copy = v;
    for (size_t i = 0; i < order.size(); ++i) v[i] = copy[order[i]];
  };
  permute(scores);
  if (!grouped) return;
  permute(instructions);
  permute(buildings);
  const auto distinct = [](std::vector<int> v) {
    std::sort(v.begin(), v.end());
    return int(std::unique(v.begin(), v.end()) - v.begin());
  };
  instruction_count = distinct(instructions);
  building_count = distinct(buildings);
  if (level > 0) {
    lower_bounds = CoverageLowerBounds(scores, instructions, buildings, NormalQuantile(level));
    confidence = level;
  }
}

const AlphaRow* MethodCalibration::Row(double alpha) const {
  const AlphaRow* best = nullptr;
  for (const auto& row : table) {
    if (best == nullptr || std::abs(row.alpha - alpha) < std::abs(best->alpha - alpha)) best = &row;
  }
  return best;
}

const SetCalibration& Calibration::Tables(SetKind kind) const {
  return kind == SetKind::kRandomized ? randomized : kind == SetKind::kTight ? tight : conservative;
}

SetCalibration& Calibration::Tables(SetKind kind) {
  return const_cast<SetCalibration&>(std::as_const(*this).Tables(kind));
}

const MethodCalibration& Calibration::For(ConformalMethod method, Coverage coverage, SetKind kind) const {
  Require(method != ConformalMethod::kTop1, "calibration: top-1 is not calibrated");
  // CP's score and set do not use u: the conservative tables hold it for every kind of set.
  if (method == ConformalMethod::kCp) return (coverage == Coverage::kAny ? conservative.any : conservative.all).cp;
  const SetCalibration& tables = Tables(kind);
  Require(tables.present,
          "calibration: the file has no tables for " + SetKindName(kind) + " sets; make one with openplace calibrate");
  const CoverageCalibration& c = coverage == Coverage::kAny ? tables.any : tables.all;
  const MethodCalibration& m = method == ConformalMethod::kAcp ? c.acp : c.raps;
  // Tables left empty in a calibration that has samples would give the full set as if it were too small.
  Require(!m.scores.empty() || calibration_samples == 0, "calibration: the " + SetKindName(kind) + " " +
                                                             ConformalMethodName(method) +
                                                             " tables are empty; make one with openplace calibrate");
  return m;
}

namespace {

// u of randomised APS for a sample: fixed by the seed and the sample's place.
double SampleU(uint64_t seed, size_t index) { return UniformFromSeed(seed, index + 0x5A17); }

struct Split {
  std::vector<const SelectionSample*> cal, val;
  std::vector<size_t> val_index;
  int validation_buildings = 0;
};

Split SplitSamples(const SampleSet& samples, const CalibrationOptions& o) {
  int buildings = 0;
  for (const auto& s : samples.samples) buildings = std::max(buildings, s.building + 1);
  Split split;
  if (buildings >= 2) {
    const std::vector<bool> validation = ValidationBuildings(buildings, o.val_fraction, o.seed);
    for (size_t i = 0; i < samples.samples.size(); ++i) {
      const SelectionSample& s = samples.samples[i];
      if (validation[size_t(s.building)]) {
        split.val.push_back(&s);
        split.val_index.push_back(i);
      } else {
        split.cal.push_back(&s);
      }
    }
    split.validation_buildings = int(std::count(validation.begin(), validation.end(), true));
    return split;
  }
  // One building: a seeded split of its samples.
  std::vector<size_t> order(samples.samples.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  Rng rng(o.seed);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
  const size_t n_val = size_t(std::floor(o.val_fraction * double(order.size())));
  for (size_t k = 0; k < order.size(); ++k) {
    if (k < n_val) {
      split.val.push_back(&samples.samples[order[k]]);
      split.val_index.push_back(order[k]);
    } else {
      split.cal.push_back(&samples.samples[order[k]]);
    }
  }
  return split;
}

// RAPS: the penalty (lambda, k_reg) with the smallest mean share of the
// building's rooms in the set at alpha = 0.1, with q_hat from one half of the
// validation samples and shares measured on the other (the paper chooses both
// on held-out data; it has one label set, here buildings of 6 to 40 rooms
// would otherwise let the large ones choose).
RapsParams ChooseRaps(const std::vector<const SelectionSample*>& val, Coverage coverage, SetKind kind,
                      const CalibrationOptions& o) {
  RapsParams best;
  if (val.size() < 20) return best;
  const size_t half = val.size() / 2;
  double best_size = std::numeric_limits<double>::infinity();
  for (const double lambda : {0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2}) {
    for (const int k_reg : {0, 1, 2, 3, 4, 6}) {
      if (lambda == 0 && k_reg > 0) continue;
      const RapsParams p{lambda, k_reg};
      std::vector<double> scores;
      for (size_t i = 0; i < half; ++i) {
        scores.push_back(Nonconformity(ConformalMethod::kRaps, val[i]->scores, val[i]->truth, coverage, kind,
                                       SampleU(o.seed, i), p));
      }
      const double q = ConformalQuantile(scores, 0.1);
      double size = 0;
      for (size_t i = half; i < val.size(); ++i) {
        size +=
            double(
                PredictionSet(ConformalMethod::kRaps, val[i]->scores, q, kind, SampleU(o.seed ^ 0xFACE, i), p).size()) /
            double(std::max<size_t>(1, val[i]->scores.size()));
      }
      size /= double(val.size() - half);
      if (size < best_size - 1e-9) {
        best_size = size;
        best = p;
      }
    }
  }
  return best;
}

MethodCalibration CalibrateMethod(ConformalMethod method, Coverage coverage, SetKind kind, const Split& split,
                                  const CalibrationOptions& o) {
  MethodCalibration m;
  if (method == ConformalMethod::kRaps) m.raps = ChooseRaps(split.val, coverage, kind, o);
  for (size_t i = 0; i < split.cal.size(); ++i) {
    m.scores.push_back(
        Nonconformity(method, split.cal[i]->scores, split.cal[i]->truth, coverage, kind, SampleU(o.seed, i), m.raps));
    m.instructions.push_back(split.cal[i]->instruction);
    m.buildings.push_back(split.cal[i]->building);
  }
  m.SetConfidence(o.confidence);
  double best_iou = -1, best_in_range = -1;
  const int steps = int(std::floor((o.alpha_max - o.alpha_min) / o.alpha_step + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    AlphaRow row;
    row.alpha = std::round((o.alpha_min + s * o.alpha_step) * 1e6) / 1e6;
    row.q_hat = m.QHat(row.alpha);
    for (size_t i = 0; i < split.val.size(); ++i) {
      const SelectionSample& v = *split.val[i];
      const auto set =
          PredictionSet(method, v.scores, row.q_hat, kind, SampleU(o.seed ^ 0xFACE, split.val_index[i]), m.raps);
      row.coverage += Covers(set, v.truth, coverage) ? 1 : 0;
      row.set_size += double(set.size());
      row.iou += SetIoU(set, v.truth);
    }
    if (!split.val.empty()) {
      row.coverage /= double(split.val.size());
      row.set_size /= double(split.val.size());
      row.iou /= double(split.val.size());
    }
    // Eq. (9): alpha* maximises the validation IoU (the first of equals).
    if (row.iou > best_iou + 1e-12) {
      best_iou = row.iou;
      m.alpha_best = row.alpha;
    }
    if (row.alpha >= o.alpha_lo - 1e-9 && row.alpha <= o.alpha_hi + 1e-9 && row.iou > best_in_range + 1e-12) {
      best_in_range = row.iou;
      m.alpha_star = row.alpha;
    }
    m.table.push_back(row);
  }
  return m;
}

}  // namespace

Calibration Calibrate(const SampleSet& samples, const EncoderRecord& encoder, const CalibrationOptions& options) {
  options.Check();
  Calibration c;
  c.encoder = encoder;
  c.options = options;
  c.skipped_samples = samples.skipped;
  c.instructions = int(samples.skipped_per_instruction.size());
  int buildings = 0;
  for (const auto& s : samples.samples) {
    buildings = std::max(buildings, s.building + 1);
    Require(!s.scores.empty(), "calibrate: a sample has no scores");
  }
  c.buildings = buildings;
  const Split split = SplitSamples(samples, options);
  c.calibration_samples = int(split.cal.size());
  c.validation_samples = int(split.val.size());
  c.validation_buildings = split.validation_buildings;
  for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
    for (const SetKind kind : {SetKind::kConservative, SetKind::kRandomized, SetKind::kTight}) {
      SetCalibration& tables = c.Tables(kind);
      CoverageCalibration& cc = coverage == Coverage::kAny ? tables.any : tables.all;
      cc.acp = CalibrateMethod(ConformalMethod::kAcp, coverage, kind, split, options);
      cc.raps = CalibrateMethod(ConformalMethod::kRaps, coverage, kind, split, options);
      if (kind == SetKind::kConservative) cc.cp = CalibrateMethod(ConformalMethod::kCp, coverage, kind, split, options);
    }
  }
  return c;
}

// The instruction typing and score scales that CalibrateMaps keeps, with the
// samples they were fitted on.
struct ScoreFit {
  ScoringParams params;
  double chosen_nll = std::numeric_limits<double>::infinity();  // the validation NLL of `params`
  SampleSet samples;
  TypeTexts type_texts;
  std::string typing;  // "prototypes", "nearest" or "logistic"
  json nll;            // validation NLL and scales per scoring mode and typing
};

// Instructions are typed three ways, each scored so that no instruction is
// typed by what saw it, and each scoring mode's scales are fitted by the
// validation buildings' NLL; the typing with the lowest NLL in
// options.scoring is kept.
ScoreFit FitScores(const std::vector<const BuildingMap*>& pointers, const std::vector<BuildingLayout>& truths,
                   const std::vector<Instruction>& instructions, const Encoder& encoder,
                   const CalibrationOptions& options, const std::vector<bool>& validation, const TypeFusion& fusion,
                   const std::vector<std::vector<double>>& type_overlap) {
  std::vector<std::string> texts;
  for (const auto& i : instructions) texts.push_back(i.text);
  const EmbeddingMatrix embedded = encoder.EncodeTexts(texts);
  // Typed against the type prototypes (mean of the bank's examples) or the
  // examples themselves (nearest), each leaving the instruction out.
  const TypePrototypes prototypes = MakeTypePrototypes(encoder, pointers.front()->vocabulary, instructions, embedded,
                                                       options.type_objects, options.type_object_weight);
  const TypeTexts examples = MakeTypeExamples(encoder, pointers.front()->vocabulary, instructions, embedded);
  // Or by a logistic regression on the bank (type_classifier.h), each
  // instruction typed by the one of ten cross-fits that did not see it; a
  // bank too small for ten folds of a few instructions each is not.
  constexpr int kFolds = 10;
  const std::vector<std::string>& vocabulary = pointers.front()->vocabulary.types;
  const bool logistic = instructions.size() >= size_t(3 * kFolds);
  const std::vector<TypeTexts> logistic_folds =
      logistic ? CrossFitTypeClassifiers(instructions, embedded, vocabulary, prototypes.base, kFolds)
               : std::vector<TypeTexts>();
  ScoreFit out;
  out.nll = json::object();
  double chosen_nll = std::numeric_limits<double>::infinity();
  for (const std::string typing_kind : {"prototypes", "nearest", "logistic"}) {
    if (typing_kind == "logistic" && !logistic) continue;
    SampleSet candidate =
        typing_kind == "prototypes" ? BuildSamples(pointers, truths, instructions, encoder, nullptr, &prototypes)
        : typing_kind == "nearest"
            ? BuildSamples(pointers, truths, instructions, encoder, &examples, nullptr, true)
            : BuildSamples(pointers, truths, instructions, encoder, nullptr, nullptr, false, &logistic_folds);
    Require(!candidate.samples.empty(),
            "calibrate: no instruction has a right room in any map (check the truth files and the instructions' "
            "room_types)");
    std::vector<ScoringSample> fit;
    for (const auto& s : candidate.samples) {
      if (pointers.size() < 2 || validation[size_t(s.building)]) fit.push_back({s.building, s.evidence, s.truth});
    }
    for (const ScoringMode mode : {ScoringMode::kDirect, ScoringMode::kTypes, ScoringMode::kMixed}) {
      if (mode == ScoringMode::kDirect && typing_kind != "prototypes") continue;  // the same either way
      const ScoringParams p = FitScoring(pointers, fit, mode, fusion, type_overlap);
      const double value = ScoringNll(pointers, fit, p);
      out.nll[mode == ScoringMode::kDirect ? "direct" : ScoringModeName(mode) + "/" + typing_kind] = {
          {"nll", CalibrationNumber(value)},
          {"direct_scale", p.direct_scale},
          {"type_scale", p.type_scale},
          {"instruction_scale", p.instruction_scale}};
      if (mode == options.scoring && value < chosen_nll) {
        chosen_nll = value;
        out.params = p;
        out.typing = typing_kind;
        out.type_texts = typing_kind == "prototypes" ? TypeTexts::PerType(prototypes.Normalized())
                         : typing_kind == "nearest"
                             ? examples
                             : FitTypeClassifier(instructions, embedded, vocabulary, prototypes.base);
        out.samples = std::move(candidate);
        candidate = SampleSet();
        break;
      }
    }
  }
  out.chosen_nll = chosen_nll;
  return out;
}

Calibration CalibrateMaps(std::vector<BuildingMap>& maps, const std::vector<BuildingLayout>& truths,
                          const std::vector<Instruction>& instructions, const Encoder& encoder,
                          const CalibrationOptions& options) {
  options.Check();
  Require(!maps.empty(), "calibrate: give at least one map");
  Require(maps.size() == truths.size(), "calibrate: give one truth file per map");
  const std::string typing = maps.front().Typing();
  for (const auto& m : maps) {
    if (m.Typing() != typing || m.shape_prior != maps.front().shape_prior) {
      throw Error("calibrate: the maps are typed differently (" + typing + " and " + m.Typing() + " in " + m.source +
                  "): calibrate labelled and unlabelled scans separately");
    }
  }
  const std::vector<bool> validation = ValidationBuildings(int(maps.size()), options.val_fraction, options.seed);
  // 1. Fusion of shape and view evidence, on the validation buildings' rooms.
  std::vector<const BuildingMap*> fit_maps;
  std::vector<std::vector<std::vector<std::string>>> fit_types;
  for (size_t b = 0; b < maps.size(); ++b) {
    if (maps.size() >= 2 && !validation[b]) continue;
    auto types = RoomTruthTypes(maps[b], truths[b]);
    for (auto& room : types) {
      for (auto& t : room) t = ShapePriorType(t);
    }
    fit_maps.push_back(&maps[b]);
    fit_types.push_back(std::move(types));
  }
  const TypeFusion fusion = FitTypeFusion(fit_maps, fit_types, options.fusion_bias);
  for (auto& m : maps) ApplyFusion(m, fusion);
  // 2. Instruction typing and score temperatures, on the validation buildings' samples.
  std::vector<const BuildingMap*> pointers;
  for (const auto& m : maps) pointers.push_back(&m);
  ScoreFit score_fit = FitScores(pointers, truths, instructions, encoder, options, validation, fusion, {});
  // How often a room of one type also serves as another in homes without a
  // room of that type (CubiCasa's living rooms are its dining rooms), from
  // the same rooms' true types; kept when it lowers the validation NLL.
  json overlap_fit = nullptr;
  if (options.type_overlap) {
    const auto overlap = FitTypeOverlap(fit_types, maps.front().posterior_types);
    ScoreFit with = FitScores(pointers, truths, instructions, encoder, options, validation, fusion, overlap);
    const bool kept = with.chosen_nll < score_fit.chosen_nll - 1e-12;
    overlap_fit = {{"nll_without", CalibrationNumber(score_fit.chosen_nll)},
                   {"nll_with", CalibrationNumber(with.chosen_nll)},
                   {"kept", kept}};
    if (kept) score_fit = std::move(with);
  }
  SampleSet& samples = score_fit.samples;
  const ScoringParams& chosen = score_fit.params;
  ScoreSamples(samples, pointers, chosen);
  // 3. The conformal part.
  Calibration c = Calibrate(samples, maps.front().encoder, options);
  c.typing = typing;
  c.shape_prior = maps.front().shape_prior;
  c.scoring = chosen;
  c.fusion_types = maps.front().posterior_types;
  c.type_texts = score_fit.type_texts;
  size_t fusion_rooms = 0;
  for (const auto& b : fit_types) {
    for (const auto& r : b) fusion_rooms += r.empty() ? 0 : 1;
  }
  c.fit = {{"validation_nll", score_fit.nll}, {"instruction_typing", score_fit.typing}, {"fusion_rooms", fusion_rooms}};
  if (!overlap_fit.is_null()) c.fit["type_overlap"] = overlap_fit;
  if (!options.type_objects.empty()) {
    size_t phrases = 0;
    for (const auto& [type, objects] : options.type_objects) phrases += objects.size();
    c.fit["type_objects"] = {{"weight", options.type_object_weight}, {"phrases", phrases}};
  }
  return c;
}

}  // namespace openplace
