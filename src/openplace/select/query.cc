#include "openplace/select/query.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

void QueryOptions::Check() const {
  if (alpha) Require(*alpha > 0 && *alpha < 1, "query: alpha must be in (0, 1)");
  if (confidence)
    Require(IsConfidence(*confidence), "query: the confidence must be 0 (the plain quantile) or in [0.5, 1)");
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
    if (options.method != ConformalMethod::kCp) result.sets = options.sets.value_or(calibration->options.sets);
    const MethodCalibration& tables = calibration->For(options.method, options.coverage, result.sets);
    // Another confidence than the file's: the bounds again, from the scores' groups (one pass).
    MethodCalibration adjusted;
    const bool other_confidence = options.confidence && *options.confidence != calibration->options.confidence;
    if (other_confidence) {
      Require(!tables.instructions.empty(),
              "query: this calibration keeps no instruction and building per score (made by an older openplace), "
              "so its confidence cannot be changed; recalibrate with openplace calibrate");
      adjusted = tables;
      adjusted.SetConfidence(*options.confidence);
    }
    const MethodCalibration& m = other_confidence ? adjusted : tables;
    result.alpha = options.alpha.value_or(options.alpha_best ? m.alpha_best : m.alpha_star);
    result.q_hat = m.QHat(result.alpha);
    raps = m.raps;
    result.calibration_samples = calibration->calibration_samples;
    result.calibration_instructions = m.instruction_count;
    result.calibration_buildings = m.building_count;
    result.confidence = m.confidence;
  }
  const double u = UniformFromSeed(options.seed, StableHash(instruction));  // the same draw on every toolchain
  const std::vector<int> set = PredictionSet(options.method, scores, result.q_hat, result.sets, u, raps);
  const auto room = [&](size_t i) {
    const RoomInfo& info = map.layout.rooms[i];
    return SelectedRoom{info.id, info.floor, info.type, scores[i], Centroid(info.polygon), map.rooms[i].goal};
  };
  for (const int i : set) result.rooms.push_back(room(size_t(i)));
  for (size_t i = 0; i < scores.size(); ++i) result.all.push_back(room(i));
  std::ostringstream g;
  if (options.method == ConformalMethod::kTop1) {
    g << "The single best-scored room, without a guarantee.";
  } else if (!std::isfinite(result.q_hat) && result.confidence > 0) {
    g << "Too few calibration instructions and buildings (" << Thousands(result.calibration_instructions) << " and "
      << Thousands(result.calibration_buildings) << ") for a " << Percent(1 - result.alpha)
      << " guarantee: every room is returned.";
  } else if (!std::isfinite(result.q_hat)) {
    g << "Too few calibration pairs (" << Thousands(result.calibration_samples) << ", at least "
      << Thousands(MinimumCalibrationSize(result.alpha)) << " needed) for a " << Percent(1 - result.alpha)
      << " guarantee: every room is returned.";
  } else {
    g << "With probability at least " << Percent(1 - result.alpha) << ", this set holds "
      << (options.coverage == Coverage::kAny ? "a room" : "every room") << " that fits (calibrated on ";
    if (result.calibration_instructions > 0) {
      g << Thousands(result.calibration_instructions) << " instructions in " << Thousands(result.calibration_buildings)
        << " buildings, " << Thousands(result.calibration_samples) << " pairs).";
    } else {
      g << Thousands(result.calibration_samples) << " instruction-building pairs).";
    }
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