#include "openplace/select/calibration.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/encode/lookup.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/io/json_number.h"
#include "openplace/io/layout.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/data_dir.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

using json = nlohmann::json;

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

TypePrototypes MakeTypePrototypes(const Encoder& encoder, const RoomTypeVocabulary& vocabulary,
                                  const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded) {
  TypePrototypes p;
  p.sums = EncodeTypes(encoder, vocabulary);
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
                       const TypeTexts* given_type_texts, const TypePrototypes* prototypes, bool leave_one_out) {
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
    const TypeTexts names =
        given_type_texts || prototypes ? TypeTexts() : TypeTexts::PerType(EncodeTypes(encoder, map.vocabulary));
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
      const TypeTexts& type_texts = given_type_texts ? *given_type_texts : prototypes ? without[q] : names;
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

void CalibrationOptions::Check() const {
  Require(val_fraction > 0 && val_fraction < 1, "calibrate: the validation fraction must be in (0, 1)");
  Require(alpha_min > 0 && alpha_max < 1 && alpha_min <= alpha_max && alpha_step > 0,
          "calibrate: the alpha grid must lie in (0, 1)");
  Require(alpha_lo >= alpha_min - 1e-9 && alpha_hi <= alpha_max + 1e-9 && alpha_lo <= alpha_hi,
          "calibrate: the alpha range must lie within the alpha grid (0.01 to 0.99) with LO <= HI");
  Require(method != ConformalMethod::kTop1, "calibrate: top-1 needs no calibration (use acp, raps or cp)");
}

const AlphaRow* MethodCalibration::Row(double alpha) const {
  const AlphaRow* best = nullptr;
  for (const auto& row : table) {
    if (best == nullptr || std::abs(row.alpha - alpha) < std::abs(best->alpha - alpha)) best = &row;
  }
  return best;
}

const MethodCalibration& Calibration::For(ConformalMethod method, Coverage coverage) const {
  Require(method != ConformalMethod::kTop1, "calibration: top-1 is not calibrated");
  const CoverageCalibration& c = coverage == Coverage::kAny ? any : all;
  if (method == ConformalMethod::kAcp) return c.acp;
  if (method == ConformalMethod::kRaps) return c.raps;
  return c.cp;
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

// RAPS: the penalty (lambda, k_reg) with the smallest mean set size at
// alpha = 0.1, with q_hat from one half of the validation samples and sizes
// measured on the other (the paper chooses both on held-out data).
RapsParams ChooseRaps(const std::vector<const SelectionSample*>& val, Coverage coverage, const CalibrationOptions& o) {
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
        scores.push_back(
            RapsNonconformity(val[i]->scores, val[i]->truth, coverage, p, o.randomized, SampleU(o.seed, i)));
      }
      const double q = ConformalQuantile(scores, 0.1);
      double size = 0;
      for (size_t i = half; i < val.size(); ++i) {
        size += double(RapsSet(val[i]->scores, q, p, o.randomized, SampleU(o.seed ^ 0xFACE, i)).size());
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

MethodCalibration CalibrateMethod(ConformalMethod method, Coverage coverage, const Split& split,
                                  const CalibrationOptions& o) {
  MethodCalibration m;
  if (method == ConformalMethod::kRaps) m.raps = ChooseRaps(split.val, coverage, o);
  for (size_t i = 0; i < split.cal.size(); ++i) {
    m.scores.push_back(Nonconformity(method, split.cal[i]->scores, split.cal[i]->truth, coverage, o.randomized,
                                     SampleU(o.seed, i), m.raps));
  }
  std::sort(m.scores.begin(), m.scores.end());
  double best_iou = -1, best_in_range = -1;
  const int steps = int(std::floor((o.alpha_max - o.alpha_min) / o.alpha_step + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    AlphaRow row;
    row.alpha = std::round((o.alpha_min + s * o.alpha_step) * 1e6) / 1e6;
    row.q_hat = m.QHat(row.alpha);
    for (size_t i = 0; i < split.val.size(); ++i) {
      const SelectionSample& v = *split.val[i];
      const auto set = PredictionSet(method, v.scores, row.q_hat, o.randomized,
                                     SampleU(o.seed ^ 0xFACE, split.val_index[i]), m.raps);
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

json Number(double v) { return std::isfinite(v) ? json(std::round(v * 1e9) / 1e9) : json(nullptr); }
double FromNumber(const json& j) { return j.is_null() ? kInfiniteQuantile : j.get<double>(); }

json MethodJson(const MethodCalibration& m, bool raps) {
  json table = json::array();
  for (const auto& r : m.table) {
    table.push_back({{"alpha", r.alpha},
                     {"q_hat", Number(r.q_hat)},
                     {"val_coverage", Number(r.coverage)},
                     {"val_set_size", Number(r.set_size)},
                     {"val_iou", Number(r.iou)}});
  }
  json scores = json::array();
  for (const double s : m.scores) scores.push_back(Number(s));
  json j = {{"alpha_star", m.alpha_star},
            {"q_hat_at_alpha_star", Number(m.QHat(m.alpha_star))},
            {"alpha_best", m.alpha_best},
            {"table", table},
            {"calibration_scores", scores}};
  if (raps) j["raps"] = {{"lambda", m.raps.lambda}, {"k_reg", m.raps.k_reg}};
  return j;
}

MethodCalibration MethodFromJson(const json& j) {
  MethodCalibration m;
  m.alpha_star = j.at("alpha_star").get<double>();
  m.alpha_best = j.value("alpha_best", m.alpha_star);
  for (const auto& r : j.at("table")) {
    m.table.push_back({r.at("alpha").get<double>(), FromNumber(r.at("q_hat")), FromNumber(r.at("val_coverage")),
                       FromNumber(r.at("val_set_size")), FromNumber(r.at("val_iou"))});
  }
  for (const auto& s : j.at("calibration_scores")) m.scores.push_back(FromNumber(s));
  std::sort(m.scores.begin(), m.scores.end());
  if (j.contains("raps")) {
    m.raps.lambda = j.at("raps").at("lambda").get<double>();
    m.raps.k_reg = JsonIntegerAt<int>(j.at("raps"), "k_reg");
    Require(m.raps.lambda >= 0 && m.raps.k_reg >= 0, "RAPS parameters must be non-negative");
  }
  return m;
}

// Rows of unit length, stored sparse: [[index, value], ...] per row.
json TypeTextsJson(const EmbeddingMatrix& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index d = 0; d < m.cols(); ++d) {
      if (m(r, d) != 0) row.push_back({d, double(m(r, d))});
    }
    rows.push_back(row);
  }
  return {{"dimension", m.cols()}, {"rows", rows}};
}

EmbeddingMatrix TypeTextsFromJson(const json& j) {
  const Eigen::Index dim = j.at("dimension").get<Eigen::Index>();
  const json& rows = j.at("rows");
  Require(dim >= 0 && dim <= (1 << 20), "type_texts dimension out of range");
  EmbeddingMatrix m = EmbeddingMatrix::Zero(Eigen::Index(rows.size()), dim);
  for (size_t r = 0; r < rows.size(); ++r) {
    for (const json& entry : rows[r]) {
      const long long d = entry.at(0).get<long long>();
      Require(d >= 0 && d < dim, "type_texts index out of range");
      const double v = entry.at(1).get<double>();
      Require(std::isfinite(v), "type_texts value is not finite");
      m(Eigen::Index(r), Eigen::Index(d)) = float(v);
    }
  }
  return m;
}

json FusionJson(const TypeFusion& f, const std::vector<std::string>& types) {
  // Arrays in the posterior types' order (a JSON object would sort the names).
  json bias = json::array();
  for (size_t t = 0; t < f.bias.size(); ++t) bias.push_back(Number(f.bias[t]));
  json j = {{"shape_weight", Number(f.shape_weight)},
            {"view_weight", Number(f.view_weight)},
            {"types", types},
            {"bias", bias}};
  if (!f.view_weights.empty()) {
    json w = json::array();
    for (const double v : f.view_weights) w.push_back(Number(v));
    j["view_weights"] = w;
  }
  if (!f.zero_shot_weights.empty()) {
    json w = json::array();
    for (const double v : f.zero_shot_weights) w.push_back(Number(v));
    j["zero_shot_weights"] = w;
  }
  if (f.centered_views) j["centered_views"] = true;
  if (!f.distinct_weights.empty()) {
    json w = json::array();
    for (const double v : f.distinct_weights) w.push_back(Number(v));
    j["distinct_weights"] = w;
  }
  if (f.view_prototypes.rows() > 0) {
    j["view_scale"] = Number(f.view_scale);
    j["view_prototypes"] = TypeTextsJson(f.view_prototypes);
    if (!f.view_prototype_types.empty()) j["view_prototypes"]["types"] = f.view_prototype_types;
  }
  return j;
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
    CoverageCalibration& cc = coverage == Coverage::kAny ? c.any : c.all;
    cc.acp = CalibrateMethod(ConformalMethod::kAcp, coverage, split, options);
    cc.raps = CalibrateMethod(ConformalMethod::kRaps, coverage, split, options);
    cc.cp = CalibrateMethod(ConformalMethod::kCp, coverage, split, options);
  }
  return c;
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
  // 2. Score temperatures, on the validation buildings' samples.
  std::vector<const BuildingMap*> pointers;
  for (const auto& m : maps) pointers.push_back(&m);
  std::vector<std::string> texts;
  for (const auto& i : instructions) texts.push_back(i.text);
  const EmbeddingMatrix embedded = encoder.EncodeTexts(texts);
  // Instructions are typed against the type prototypes (mean of the bank's
  // examples) or against the examples themselves (nearest); each is scored
  // leaving the instruction out, and the better by validation NLL is kept.
  const TypePrototypes prototypes = MakeTypePrototypes(encoder, maps.front().vocabulary, instructions, embedded);
  const TypeTexts examples = MakeTypeExamples(encoder, maps.front().vocabulary, instructions, embedded);
  json nll = json::object();
  ScoringParams chosen;
  SampleSet samples;
  TypeTexts chosen_texts;
  double chosen_nll = std::numeric_limits<double>::infinity();
  for (const std::string typing_kind : {"prototypes", "nearest"}) {
    SampleSet candidate = typing_kind == "prototypes"
                              ? BuildSamples(pointers, truths, instructions, encoder, nullptr, &prototypes)
                              : BuildSamples(pointers, truths, instructions, encoder, &examples, nullptr, true);
    Require(!candidate.samples.empty(),
            "calibrate: no instruction has a right room in any map (check the truth files and the instructions' "
            "room_types)");
    std::vector<ScoringSample> fit;
    for (const auto& s : candidate.samples) {
      if (maps.size() < 2 || validation[size_t(s.building)]) fit.push_back({s.building, s.evidence, s.truth});
    }
    for (const ScoringMode mode : {ScoringMode::kDirect, ScoringMode::kTypes, ScoringMode::kMixed}) {
      if (mode == ScoringMode::kDirect && typing_kind != "prototypes") continue;  // the same either way
      const ScoringParams p = FitScoring(pointers, fit, mode, fusion);
      const double value = ScoringNll(pointers, fit, p);
      nll[mode == ScoringMode::kDirect ? "direct" : ScoringModeName(mode) + "/" + typing_kind] = {
          {"nll", Number(value)},
          {"direct_scale", p.direct_scale},
          {"type_scale", p.type_scale},
          {"instruction_scale", p.instruction_scale}};
      if (mode == options.scoring && value < chosen_nll) {
        chosen_nll = value;
        chosen = p;
        chosen_texts = typing_kind == "prototypes" ? TypeTexts::PerType(prototypes.Normalized()) : examples;
        samples = std::move(candidate);
        candidate = SampleSet();
        break;
      }
    }
  }
  ScoreSamples(samples, pointers, chosen);
  // 3. The conformal part.
  Calibration c = Calibrate(samples, maps.front().encoder, options);
  c.typing = typing;
  c.shape_prior = maps.front().shape_prior;
  c.scoring = chosen;
  c.fusion_types = maps.front().posterior_types;
  c.type_texts = chosen_texts;
  c.fit = {{"validation_nll", nll}, {"fusion_rooms", [&] {
                                       size_t n = 0;
                                       for (const auto& b : fit_types)
                                         for (const auto& r : b) n += r.empty() ? 0 : 1;
                                       return n;
                                     }()}};
  return c;
}

namespace {

// Objects, and arrays that hold objects or nested rows, one member per line;
// arrays of numbers and strings, or of such arrays (a sparse row's [index,
// value] pairs), on one line. A line per number made the shipped file 5.7 MB.
bool IsFlat(const json& array) {
  for (const json& e : array) {
    if (e.is_object()) return false;
    if (e.is_array()) {
      for (const json& x : e) {
        if (x.is_structured()) return false;
      }
    }
  }
  return true;
}

void DumpReadable(const json& j, int depth, std::string& out) {
  const bool object = j.is_object();
  if (!(object || (j.is_array() && !IsFlat(j))) || j.empty()) {
    out += j.dump();
    return;
  }
  out += object ? "{\n" : "[\n";
  bool first = true;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!first) out += ",\n";
    first = false;
    out.append(size_t(depth + 1), ' ');
    if (object) out += json(it.key()).dump() + ": ";
    DumpReadable(*it, depth + 1, out);
  }
  out += "\n";
  out.append(size_t(depth), ' ');
  out += object ? "}" : "]";
}

}  // namespace

void WriteCalibration(const std::filesystem::path& path, const Calibration& c) {
  const auto coverage_json = [](const CoverageCalibration& cc) {
    return json{
        {"acp", MethodJson(cc.acp, false)}, {"raps", MethodJson(cc.raps, true)}, {"cp", MethodJson(cc.cp, false)}};
  };
  const json doc = {{"format", "openplace-calibration"},
                    {"format_version", 2},
                    {"encoder",
                     {{"name", c.encoder.name},
                      {"identity", c.encoder.identity},
                      {"dimension", c.encoder.dimension},
                      {"logit_scale", c.encoder.logit_scale},
                      {"options", c.encoder.options}}},
                    {"typing", c.typing},
                    {"shape_prior", c.shape_prior},
                    {"scoring",
                     {{"mode", ScoringModeName(c.scoring.mode)},
                      {"direct_scale", Number(c.scoring.direct_scale)},
                      {"type_scale", Number(c.scoring.type_scale)},
                      {"instruction_scale", Number(c.scoring.instruction_scale)},
                      {"fusion", FusionJson(c.scoring.fusion, c.fusion_types)}}},
                    {"method", ConformalMethodName(c.options.method)},
                    {"coverage", CoverageName(c.options.coverage)},
                    {"alpha_range", {c.options.alpha_lo, c.options.alpha_hi}},
                    {"randomized", c.options.randomized},
                    {"seed", c.options.seed},
                    {"val_fraction", c.options.val_fraction},
                    {"samples",
                     {{"calibration", c.calibration_samples},
                      {"validation", c.validation_samples},
                      {"skipped_no_true_room", c.skipped_samples},
                      {"buildings", c.buildings},
                      {"validation_buildings", c.validation_buildings},
                      {"instructions", c.instructions}}},
                    {"alpha_star", c.For(c.options.method).alpha_star},
                    {"fit", c.fit},
                    {"type_texts",
                     [&] {
                       json j = TypeTextsJson(c.type_texts.rows);
                       j["types"] = c.type_texts.type;
                       return j;
                     }()},
                    {"any", coverage_json(c.any)},
                    {"all", coverage_json(c.all)},
                    {"sources", c.sources}};
  std::string text;
  DumpReadable(doc, 0, text);
  WriteFileAtomically(path, text + "\n");
}

Calibration ReadCalibration(const std::filesystem::path& path) {
  Calibration c;
  try {
    const json doc = json::parse(ReadFileToString(path, size_t(1) << 28));
    if (doc.value("format", "") != "openplace-calibration") throw Error("not an openplace calibration file");
    const int version = JsonIntegerOr<int>(doc, "format_version", 1);
    if (version < 2) throw Error("made by an older openplace (format_version 1); recalibrate with openplace calibrate");
    if (version > 2) throw Error("made by a newer openplace (format_version " + std::to_string(version) + ")");
    const json& enc = doc.at("encoder");
    c.encoder = {enc.value("name", ""), enc.at("identity").get<std::string>(), JsonIntegerOr<int>(enc, "dimension", 0),
                 enc.value("logit_scale", 1.0), enc.value("options", json::object())};
    c.typing = doc.value("typing", "views");
    c.shape_prior = doc.value("shape_prior", "");
    const json& sc = doc.at("scoring");
    c.scoring.mode = ParseScoringMode(sc.value("mode", "direct"));
    c.scoring.direct_scale = FromNumber(sc.at("direct_scale"));
    c.scoring.type_scale = FromNumber(sc.at("type_scale"));
    c.scoring.instruction_scale = FromNumber(sc.at("instruction_scale"));
    Require(std::isfinite(c.scoring.direct_scale) && std::isfinite(c.scoring.type_scale) &&
                std::isfinite(c.scoring.instruction_scale),
            "the scoring scales must be finite");
    const json& fusion = sc.at("fusion");
    c.scoring.fusion.shape_weight = FromNumber(fusion.at("shape_weight"));
    c.scoring.fusion.view_weight = FromNumber(fusion.at("view_weight"));
    if (fusion.contains("view_weights")) {
      for (const auto& v : fusion.at("view_weights")) c.scoring.fusion.view_weights.push_back(FromNumber(v));
    }
    if (fusion.contains("zero_shot_weights")) {
      for (const auto& v : fusion.at("zero_shot_weights")) c.scoring.fusion.zero_shot_weights.push_back(FromNumber(v));
    }
    c.scoring.fusion.centered_views = fusion.value("centered_views", false);
    if (fusion.contains("distinct_weights")) {
      for (const auto& v : fusion.at("distinct_weights")) c.scoring.fusion.distinct_weights.push_back(FromNumber(v));
    }
    if (fusion.contains("view_prototypes")) {
      c.scoring.fusion.view_scale = FromNumber(fusion.at("view_scale"));
      Require(std::isfinite(c.scoring.fusion.view_scale) && c.scoring.fusion.view_scale > 0,
              "view_scale must be positive");
      c.scoring.fusion.view_prototypes = TypeTextsFromJson(fusion.at("view_prototypes"));
      c.scoring.fusion.view_prototype_types = fusion.at("view_prototypes").value("types", std::vector<int>{});
      Require(c.scoring.fusion.view_prototype_types.empty() ||
                  c.scoring.fusion.view_prototype_types.size() == size_t(c.scoring.fusion.view_prototypes.rows()),
              "one type per view prototype");
      for (const int t : c.scoring.fusion.view_prototype_types) {
        Require(t >= 0 && size_t(t) < fusion.at("types").size(), "a view prototype's type is out of range");
      }
    }
    c.fusion_types = fusion.at("types").get<std::vector<std::string>>();
    for (const auto& value : fusion.at("bias")) c.scoring.fusion.bias.push_back(FromNumber(value));
    Require(c.scoring.fusion.bias.empty() || c.scoring.fusion.bias.size() == c.fusion_types.size(),
            "one fusion bias per type");
    Require(c.scoring.fusion.view_weights.empty() || c.scoring.fusion.view_weights.size() == c.fusion_types.size(),
            "one view weight per type");
    Require(c.scoring.fusion.zero_shot_weights.empty() ||
                c.scoring.fusion.zero_shot_weights.size() == c.fusion_types.size(),
            "one zero-shot weight per type");
    Require(
        c.scoring.fusion.distinct_weights.empty() || c.scoring.fusion.distinct_weights.size() == c.fusion_types.size(),
        "one distinctness weight per type");
    c.options.method = ParseConformalMethod(doc.at("method").get<std::string>());
    c.options.coverage = ParseCoverage(doc.at("coverage").get<std::string>());
    const auto range = doc.value("alpha_range", std::vector<double>{0.05, 0.3});
    Require(range.size() == 2, "alpha_range must be [LO, HI]");
    c.options.alpha_lo = range[0];
    c.options.alpha_hi = range[1];
    c.options.randomized = doc.value("randomized", false);
    c.options.seed = JsonIntegerOr<uint64_t>(doc, "seed", uint64_t(1));
    c.options.val_fraction = doc.value("val_fraction", 0.3);
    const json& s = doc.at("samples");
    c.calibration_samples = JsonIntegerAt<int>(s, "calibration");
    c.validation_samples = JsonIntegerAt<int>(s, "validation");
    c.skipped_samples = JsonIntegerOr<int>(s, "skipped_no_true_room", 0);
    c.buildings = JsonIntegerOr<int>(s, "buildings", 0);
    c.validation_buildings = JsonIntegerOr<int>(s, "validation_buildings", 0);
    c.instructions = JsonIntegerOr<int>(s, "instructions", 0);
    c.fit = doc.value("fit", json::object());
    if (doc.contains("type_texts")) {
      c.type_texts.rows = TypeTextsFromJson(doc.at("type_texts"));
      c.type_texts.type = JsonIntegersAt<int>(doc.at("type_texts"), "types");
      Require(c.type_texts.type.size() == size_t(c.type_texts.rows.rows()), "one type per type text");
      c.type_texts.instruction.assign(c.type_texts.type.size(), -1);
    }
    for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
      const json& j = doc.at(CoverageName(coverage));
      CoverageCalibration& cc = coverage == Coverage::kAny ? c.any : c.all;
      cc.acp = MethodFromJson(j.at("acp"));
      cc.raps = MethodFromJson(j.at("raps"));
      cc.cp = MethodFromJson(j.at("cp"));
      for (const MethodCalibration* m : {&cc.acp, &cc.raps, &cc.cp}) {
        if (int(m->scores.size()) != c.calibration_samples)
          throw Error("the calibration scores do not match the sample count");
      }
    }
    c.sources = doc.value("sources", std::vector<std::string>{});
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(path.string(), std::string("bad calibration file: ") + e.what());
  }
  return c;
}

std::string CalibrationName(const BuildingMap& map) {
  return map.encoder.name + (map.Typing() == "shape" ? "-shape" : "");
}

std::optional<std::filesystem::path> ShippedCalibration(const std::string& name) {
  return FindDataFile(std::filesystem::path("calibration") / (name + ".json"));
}

void CheckCalibrationFits(const Calibration& c, const BuildingMap& map, const std::string& path) {
  if (c.encoder.identity != map.encoder.identity) {
    throw FileError(path, "made with encoder " + c.encoder.identity + ", but the map uses " + map.encoder.identity +
                              "; recalibrate with openplace calibrate");
  }
  if (c.typing != map.Typing()) {
    throw FileError(path, "made for maps whose rooms are typed from " + c.typing + ", but this map's are typed from " +
                              map.Typing() + " (" +
                              (map.Typing() == "shape" ? "an unlabelled scan or a 2D map" : "a labelled scan") +
                              "); use the calibration for " + CalibrationName(map) +
                              " or make one with openplace calibrate");
  }
  if (!c.fusion_types.empty() && c.fusion_types != map.posterior_types) {
    throw FileError(path, "its type fusion is over other room types than the map's; recalibrate");
  }
  if (c.shape_prior != map.shape_prior) {
    throw FileError(path, "made with room-shape prior '" + c.shape_prior + "', but the map was built with '" +
                              map.shape_prior + "'; rebuild the map or recalibrate");
  }
}

void QueryOptions::Check() const {
  if (alpha) Require(*alpha > 0 && *alpha < 1, "query: alpha must be in (0, 1)");
}

namespace {

// Whether a map was fused with this fusion. The prototypes are compared by
// shape only (they are fitted with the weights and biases, which are
// compared exactly): comparing their contents would cost each query a pass
// over them.
bool SameFusion(const TypeFusion& a, const TypeFusion& b) {
  return a.shape_weight == b.shape_weight && a.view_weight == b.view_weight && a.view_weights == b.view_weights &&
         a.zero_shot_weights == b.zero_shot_weights && a.distinct_weights == b.distinct_weights &&
         a.centered_views == b.centered_views && a.view_prototype_types == b.view_prototype_types && a.bias == b.bias &&
         a.view_scale == b.view_scale && a.view_prototypes.rows() == b.view_prototypes.rows() &&
         a.view_prototypes.cols() == b.view_prototypes.cols();
}

std::string Percent(double p) {
  std::ostringstream out;
  out.precision(3);
  out << 100 * p << "%";
  return out.str();
}

std::string Thousands(int n) {
  std::string s = std::to_string(n);
  for (int i = int(s.size()) - 3; i > 0; i -= 3) s.insert(size_t(i), ",");
  return s;
}

}  // namespace

QueryResult QueryEmbedded(const BuildingMap& map_in, const Calibration* calibration, const std::string& instruction,
                          const Eigen::VectorXf& text, const TypeTexts& type_texts, const QueryOptions& options) {
  options.Check();
  // The calibration's fusion of type evidence; re-fused on a copy when the
  // caller did not apply it.
  std::optional<BuildingMap> refused;
  if (calibration != nullptr && !SameFusion(map_in.fusion, calibration->scoring.fusion) &&
      map_in.posterior_types.size() == calibration->scoring.fusion.bias.size()) {
    refused = map_in;
    ApplyFusion(*refused, calibration->scoring.fusion);
  }
  const BuildingMap& map = refused ? *refused : map_in;
  QueryResult result;
  result.instruction = instruction;
  result.method = options.method;
  result.coverage = options.coverage;
  const InstructionEvidence evidence = EvidenceFor(map, text, type_texts);
  // A reference: the calibration's fusion holds its view prototypes, too big to copy per query.
  ScoringParams uncalibrated;
  uncalibrated.direct_scale = map.encoder.logit_scale;
  const ScoringParams& scoring = calibration != nullptr ? calibration->scoring : uncalibrated;
  const std::vector<double> scores = ScoreRooms(map, evidence, scoring);
  if (scoring.type_scale != 0) {
    const std::vector<double> p = InstructionTypeProbabilities(map, evidence.type_cosines, scoring.instruction_scale);
    for (size_t t = 0; t < p.size() && t < map.posterior_types.size(); ++t) {
      if (p[t] > 0) result.instruction_types.emplace_back(map.posterior_types[t], p[t]);
    }
    std::stable_sort(result.instruction_types.begin(), result.instruction_types.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
  }
  bool any_room = false;
  for (const MapRoom& room : map.rooms) any_room = any_room || room.embedding.informative() || room.has_shape();
  result.informative = text.squaredNorm() > 0 && any_room;
  RapsParams raps;
  if (options.method == ConformalMethod::kTop1) {
    result.alpha = options.alpha.value_or(0);
    result.q_hat = 0;
  } else {
    Require(calibration != nullptr,
            "query: method " + ConformalMethodName(options.method) + " needs a calibration file");
    const MethodCalibration& m = calibration->For(options.method, options.coverage);
    result.alpha = options.alpha.value_or(options.alpha_best ? m.alpha_best : m.alpha_star);
    result.q_hat = m.QHat(result.alpha);
    raps = m.raps;
    result.calibration_samples = calibration->calibration_samples;
  }
  const double u = UniformFromSeed(options.seed, StableHash(instruction));  // the same draw on every toolchain
  const std::vector<int> set = PredictionSet(options.method, scores, result.q_hat, options.randomized, u, raps);
  const auto room = [&](size_t i) {
    const RoomInfo& info = map.layout.rooms[i];
    return SelectedRoom{info.id, info.floor, info.type, scores[i], Centroid(info.polygon), map.rooms[i].goal};
  };
  for (const int i : set) result.rooms.push_back(room(size_t(i)));
  for (size_t i = 0; i < scores.size(); ++i) result.all.push_back(room(i));
  std::ostringstream g;
  if (options.method == ConformalMethod::kTop1) {
    g << "The single best-scored room, without a guarantee.";
  } else if (!std::isfinite(result.q_hat)) {
    g << "Too few calibration pairs (" << Thousands(result.calibration_samples) << ", at least "
      << Thousands(MinimumCalibrationSize(result.alpha)) << " needed) for a " << Percent(1 - result.alpha)
      << " guarantee: every room is returned.";
  } else {
    g << "With probability at least " << Percent(1 - result.alpha) << ", this set holds "
      << (options.coverage == Coverage::kAny ? "a room" : "every room") << " that fits (calibrated on "
      << Thousands(result.calibration_samples) << " instruction-building pairs).";
  }
  if (!result.informative)
    g << " The encoder could read nothing in the instruction or the map, so the scores are uniform.";
  result.guarantee = g.str();
  return result;
}

QueryResult Query(const BuildingMap& map, const Encoder& encoder, const Calibration* calibration,
                  const std::string& instruction, const QueryOptions& options) {
  Require(instruction.find_first_not_of(" \t\r\n") != std::string::npos, "query: the instruction is empty");
  Require(map.encoder.identity == encoder.Identity(),
          "query: the map was built with encoder " + map.encoder.identity + ", this encoder is " + encoder.Identity());
  if (calibration != nullptr && calibration->encoder.identity != encoder.Identity()) {
    throw Error("query: the calibration was made with encoder " + calibration->encoder.identity + ", not " +
                encoder.Identity() + "; run openplace calibrate for this encoder");
  }
  const EmbeddingMatrix text = encoder.EncodeTexts({instruction});
  if (calibration != nullptr && calibration->type_texts.rows.rows() > 0) {
    return QueryEmbedded(map, calibration, instruction, text.row(0).transpose(), calibration->type_texts, options);
  }
  const TypeTexts names = TypeTexts::PerType(EncodeTypes(encoder, map.vocabulary));
  return QueryEmbedded(map, calibration, instruction, text.row(0).transpose(), names, options);
}

}  // namespace openplace
