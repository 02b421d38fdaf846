#include "openplace/select/query_json.h"

#include <cmath>

namespace openplace {

nlohmann::ordered_json QueryResultJson(const QueryResult& r, const std::string& calibration_path) {
  // Millimetres are as fine as a goal needs, and keep the document short.
  const auto point = [](const Vec2& p) {
    return nlohmann::ordered_json::array({std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000});
  };
  nlohmann::ordered_json j;
  j["instruction"] = r.instruction;
  j["method"] = ConformalMethodName(r.method);
  j["coverage"] = CoverageName(r.coverage);
  j["randomized"] = r.randomized();
  j["sets"] = SetKindName(r.sets);
  j["alpha"] = r.alpha;
  j["q_hat"] = std::isfinite(r.q_hat) ? nlohmann::ordered_json(r.q_hat) : nlohmann::ordered_json(nullptr);
  nlohmann::ordered_json rooms = nlohmann::ordered_json::array();
  for (const auto& room : r.rooms) {
    rooms.push_back({{"id", room.id},
                     {"floor", room.floor},
                     {"type", room.type},
                     {"score", room.score},
                     {"centroid", point(room.centroid)},
                     {"goal", point(room.goal)}});
  }
  j["rooms"] = rooms;
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const auto& room : r.all) all.push_back({{"id", room.id}, {"floor", room.floor}, {"score", room.score}});
  j["all_scores"] = all;
  j["set_size"] = r.rooms.size();
  j["calibration"] = calibration_path;
  j["calibration_samples"] = r.calibration_samples;
  j["calibration_instructions"] = r.calibration_instructions;
  j["calibration_buildings"] = r.calibration_buildings;
  j["confidence"] = r.confidence;
  j["informative"] = r.informative;
  j["guarantee"] = r.guarantee;
  nlohmann::ordered_json read_as = nlohmann::ordered_json::array();
  for (const auto& [type, p] : r.instruction_types) read_as.push_back({{"type", type}, {"probability", p}});
  j["instruction_types"] = read_as;
  return j;
}

}  // namespace openplace
