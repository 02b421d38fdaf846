#include "openplace/select/calibration_file.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/io/json_number.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {

using json = nlohmann::json;

json CalibrationNumber(double v) { return std::isfinite(v) ? json(std::round(v * 1e9) / 1e9) : json(nullptr); }

namespace {

// O[s][t] over the fusion types (rows, then columns); [] for the identity.
json OverlapJson(const std::vector<std::vector<double>>& overlap) {
  json rows = json::array();
  for (const auto& row : overlap) {
    json r = json::array();
    for (const double v : row) r.push_back(CalibrationNumber(v));
    rows.push_back(r);
  }
  return rows;
}

double FromNumber(const json& j) { return j.is_null() ? kInfiniteQuantile : j.get<double>(); }

json MethodJson(const MethodCalibration& m, bool raps) {
  json table = json::array();
  for (const auto& r : m.table) {
    table.push_back({{"alpha", r.alpha},
                     {"q_hat", CalibrationNumber(r.q_hat)},
                     {"val_coverage", CalibrationNumber(r.coverage)},
                     {"val_set_size", CalibrationNumber(r.set_size)},
                     {"val_iou", CalibrationNumber(r.iou)}});
  }
  json scores = json::array();
  for (const double s : m.scores) scores.push_back(CalibrationNumber(s));
  json j = {{"alpha_star", m.alpha_star},
            {"q_hat_at_alpha_star", CalibrationNumber(m.QHat(m.alpha_star))},
            {"alpha_best", m.alpha_best},
            {"table", table},
            {"calibration_scores", scores}};
  if (!m.instructions.empty()) {
    j["calibration_instructions"] = m.instructions;
    j["calibration_buildings"] = m.buildings;
  }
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
  // Version 5: each score's instruction and building (SetConfidence sorts them all).
  if (j.contains("calibration_instructions")) {
    m.instructions = JsonIntegersAt<int>(j, "calibration_instructions");
    m.buildings = JsonIntegersAt<int>(j, "calibration_buildings");
    Require(m.instructions.size() == m.scores.size() && m.buildings.size() == m.scores.size(),
            "one instruction and one building per calibration score");
    for (size_t i = 0; i < m.scores.size(); ++i) {
      Require(m.instructions[i] >= 0 && m.buildings[i] >= 0, "instruction and building indices must be >= 0");
    }
  }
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
  for (size_t t = 0; t < f.bias.size(); ++t) bias.push_back(CalibrationNumber(f.bias[t]));
  json j = {{"shape_weight", CalibrationNumber(f.shape_weight)},
            {"view_weight", CalibrationNumber(f.view_weight)},
            {"types", types},
            {"bias", bias}};
  if (!f.view_weights.empty()) {
    json w = json::array();
    for (const double v : f.view_weights) w.push_back(CalibrationNumber(v));
    j["view_weights"] = w;
  }
  if (!f.zero_shot_weights.empty()) {
    json w = json::array();
    for (const double v : f.zero_shot_weights) w.push_back(CalibrationNumber(v));
    j["zero_shot_weights"] = w;
  }
  if (f.centered_views) j["centered_views"] = true;
  if (!f.distinct_weights.empty()) {
    json w = json::array();
    for (const double v : f.distinct_weights) w.push_back(CalibrationNumber(v));
    j["distinct_weights"] = w;
  }
  if (f.view_prototypes.rows() > 0) {
    j["view_scale"] = CalibrationNumber(f.view_scale);
    j["view_prototypes"] = TypeTextsJson(f.view_prototypes);
    if (!f.view_prototype_types.empty()) j["view_prototypes"]["types"] = f.view_prototype_types;
  }
  return j;
}

}  // namespace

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
  // Randomised and tight sets: ACP and RAPS only (CP's tables are the conservative ones).
  const auto randomized_json = [](const CoverageCalibration& cc) {
    return json{{"acp", MethodJson(cc.acp, false)}, {"raps", MethodJson(cc.raps, true)}};
  };
  Require(c.conservative.present && c.randomized.present,
          "calibration: only a calibration with conservative and randomised tables can be written");
  json doc = {
      {"format", "openplace-calibration"},
      {"format_version", 5},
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
        {"direct_scale", CalibrationNumber(c.scoring.direct_scale)},
        {"type_scale", CalibrationNumber(c.scoring.type_scale)},
        {"instruction_scale", CalibrationNumber(c.scoring.instruction_scale)},
        {"fusion", FusionJson(c.scoring.fusion, c.fusion_types)},
        {"type_overlap", OverlapJson(c.scoring.type_overlap)}}},
      {"method", ConformalMethodName(c.options.method)},
      {"coverage", CoverageName(c.options.coverage)},
      {"alpha_range", {c.options.alpha_lo, c.options.alpha_hi}},
      {"randomized", c.options.sets == SetKind::kRandomized},
      {"sets", SetKindName(c.options.sets)},
      {"seed", c.options.seed},
      {"val_fraction", c.options.val_fraction},
      {"confidence", c.options.confidence},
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
      {"any", coverage_json(c.conservative.any)},
      {"all", coverage_json(c.conservative.all)},
      {"randomized_sets", {{"any", randomized_json(c.randomized.any)}, {"all", randomized_json(c.randomized.all)}}},
      {"sources", c.sources}};
  if (c.tight.present) {
    doc["tight_sets"] = {{"any", randomized_json(c.tight.any)}, {"all", randomized_json(c.tight.all)}};
  }
  std::string text;
  DumpReadable(doc, 0, text);
  WriteFileAtomically(path, text + "\n");
}

namespace {

// The scoring's fusion block; `types` gets the types its per-type vectors are over.
TypeFusion FusionFromJson(const json& fusion, std::vector<std::string>& types) {
  TypeFusion f;
  types = fusion.at("types").get<std::vector<std::string>>();
  // An optional per-type vector: absent is empty, present must have one entry per type.
  const auto per_type = [&](const char* key, const char* what) {
    std::vector<double> values;
    if (fusion.contains(key)) {
      for (const auto& v : fusion.at(key)) values.push_back(FromNumber(v));
    }
    Require(values.empty() || values.size() == types.size(), std::string("one ") + what + " per type");
    return values;
  };
  f.shape_weight = FromNumber(fusion.at("shape_weight"));
  f.view_weight = FromNumber(fusion.at("view_weight"));
  f.view_weights = per_type("view_weights", "view weight");
  f.zero_shot_weights = per_type("zero_shot_weights", "zero-shot weight");
  f.distinct_weights = per_type("distinct_weights", "distinctness weight");
  f.centered_views = fusion.value("centered_views", false);
  if (fusion.contains("view_prototypes")) {
    f.view_scale = FromNumber(fusion.at("view_scale"));
    Require(std::isfinite(f.view_scale) && f.view_scale > 0, "view_scale must be positive");
    f.view_prototypes = TypeTextsFromJson(fusion.at("view_prototypes"));
    f.view_prototype_types = fusion.at("view_prototypes").value("types", std::vector<int>{});
    Require(f.view_prototype_types.empty() || f.view_prototype_types.size() == size_t(f.view_prototypes.rows()),
            "one type per view prototype");
    for (const int t : f.view_prototype_types) {
      Require(t >= 0 && size_t(t) < types.size(), "a view prototype's type is out of range");
    }
  }
  for (const auto& value : fusion.at("bias")) f.bias.push_back(FromNumber(value));
  Require(f.bias.empty() || f.bias.size() == types.size(), "one fusion bias per type");
  return f;
}

// The `scoring` block: mode, scales, fusion and type overlap.
void ReadScoring(const json& doc, Calibration& c) {
  const json& sc = doc.at("scoring");
  c.scoring.mode = ParseScoringMode(sc.value("mode", "direct"));
  c.scoring.direct_scale = FromNumber(sc.at("direct_scale"));
  c.scoring.type_scale = FromNumber(sc.at("type_scale"));
  c.scoring.instruction_scale = FromNumber(sc.at("instruction_scale"));
  Require(std::isfinite(c.scoring.direct_scale) && std::isfinite(c.scoring.type_scale) &&
              std::isfinite(c.scoring.instruction_scale),
          "the scoring scales must be finite");
  c.scoring.fusion = FusionFromJson(sc.at("fusion"), c.fusion_types);
  // Version 3 files have none: rooms score by their own types.
  if (sc.contains("type_overlap") && !sc.at("type_overlap").empty()) {
    for (const auto& row : sc.at("type_overlap")) {
      std::vector<double> values;
      for (const auto& v : row) {
        values.push_back(FromNumber(v));
        Require(values.back() >= 0 && values.back() <= 1, "scoring.type_overlap: shares must be in [0, 1]");
      }
      Require(values.size() == c.fusion_types.size(), "scoring.type_overlap: one column per fusion type");
      c.scoring.type_overlap.push_back(std::move(values));
    }
    Require(c.scoring.type_overlap.size() == c.fusion_types.size(), "scoring.type_overlap: one row per fusion type");
  }
}

// The defaults for queries and the split: method, coverage, alpha range, sets, seed, confidence.
void ReadOptions(const json& doc, Calibration& c) {
  c.options.method = ParseConformalMethod(doc.at("method").get<std::string>());
  c.options.coverage = ParseCoverage(doc.at("coverage").get<std::string>());
  const auto range = doc.value("alpha_range", std::vector<double>{0.05, 0.3});
  Require(range.size() == 2, "alpha_range must be [LO, HI]");
  c.options.alpha_lo = range[0];
  c.options.alpha_hi = range[1];
  c.options.sets = doc.contains("sets")             ? ParseSetKind(doc.at("sets").get<std::string>())
                   : doc.value("randomized", false) ? SetKind::kRandomized
                                                    : SetKind::kConservative;
  c.options.seed = JsonIntegerOr<uint64_t>(doc, "seed", uint64_t(1));
  c.options.val_fraction = doc.value("val_fraction", 0.3);
  // Older files keep no groups and always had the plain quantile.
  c.options.confidence = doc.value("confidence", 0.0);
  Require(IsConfidence(c.options.confidence), "confidence must be 0 or in [0.5, 1)");
}

// The conformal tables of every kind of set, each method's thresholds at the file's confidence.
void ReadTables(const json& doc, int version, Calibration& c) {
  // Format 2 holds one kind of set, the file's `randomized` one; its CP tables serve both.
  const bool randomized_main = c.options.sets == SetKind::kRandomized;
  SetCalibration& main = version >= 3 || !randomized_main ? c.conservative : c.randomized;
  for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
    const json& j = doc.at(CoverageName(coverage));
    CoverageCalibration& cc = coverage == Coverage::kAny ? main.any : main.all;
    cc.acp = MethodFromJson(j.at("acp"));
    cc.raps = MethodFromJson(j.at("raps"));
    CoverageCalibration& cp = coverage == Coverage::kAny ? c.conservative.any : c.conservative.all;
    cp.cp = MethodFromJson(j.at("cp"));
    std::vector<MethodCalibration*> read = {&cc.acp, &cc.raps, &cp.cp};
    // The ACP and RAPS tables of another kind of set, under `key`.
    const auto read_kind = [&](const char* key, SetCalibration& kind) {
      const json& k = doc.at(key).at(CoverageName(coverage));
      CoverageCalibration& kc = coverage == Coverage::kAny ? kind.any : kind.all;
      kc.acp = MethodFromJson(k.at("acp"));
      kc.raps = MethodFromJson(k.at("raps"));
      read.push_back(&kc.acp);
      read.push_back(&kc.raps);
    };
    if (version >= 3) read_kind("randomized_sets", c.randomized);
    if (doc.contains("tight_sets")) read_kind("tight_sets", c.tight);
    for (MethodCalibration* m : read) {
      if (int(m->scores.size()) != c.calibration_samples)
        throw Error("the calibration scores do not match the sample count");
      m->SetConfidence(c.options.confidence);
    }
  }
  if (version < 3) (randomized_main ? c.conservative : c.randomized).present = false;
  c.tight.present = doc.contains("tight_sets");
  Require(c.tight.present || c.options.sets != SetKind::kTight, "its default sets are tight but it has no tight_sets");
}

}  // namespace

Calibration ReadCalibration(const std::filesystem::path& path) {
  Calibration c;
  try {
    const json doc = json::parse(ReadFileToString(path, size_t(1) << 28));
    if (doc.value("format", "") != "openplace-calibration") throw Error("not an openplace calibration file");
    const int version = JsonIntegerOr<int>(doc, "format_version", 1);
    if (version < 2) throw Error("made by an older openplace (format_version 1); recalibrate with openplace calibrate");
    if (version > 5) throw Error("made by a newer openplace (format_version " + std::to_string(version) + ")");
    const json& enc = doc.at("encoder");
    c.encoder = {enc.value("name", ""), enc.at("identity").get<std::string>(), JsonIntegerOr<int>(enc, "dimension", 0),
                 enc.value("logit_scale", 1.0), enc.value("options", json::object())};
    c.typing = doc.value("typing", "views");
    c.shape_prior = doc.value("shape_prior", "");
    ReadScoring(doc, c);
    ReadOptions(doc, c);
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
    ReadTables(doc, version, c);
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

}  // namespace openplace
