#pragma once
// The JSON document of one query: what `openplace query --json` prints and
// what `openplace serve` answers to POST /query (docs/API.md), so that both
// say the same thing in the same bytes.
#include <nlohmann/json.hpp>
#include <string>

#include "openplace/select/query.h"

namespace openplace {

// Keys in a fixed order: instruction, method, coverage, alpha, q_hat (null
// when the calibration is too small for alpha), rooms (the set: id, floor,
// type, score, centroid, goal), all_scores, set_size, calibration (its path),
// calibration_samples, informative, guarantee, instruction_types.
nlohmann::ordered_json QueryResultJson(const QueryResult& result, const std::string& calibration_path);

}  // namespace openplace
