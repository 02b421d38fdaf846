#include "openplace/select/score_lines.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "openplace/io/json_number.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {

void CheckScoreLine(const ScoreLine& s, bool need_truth) {
  if (s.scores.empty()) throw Error("no scores");
  double total = 0;
  for (const double v : s.scores) {
    if (!(v >= 0) || !std::isfinite(v)) throw Error("scores must be finite and non-negative");
    total += v;
  }
  if (std::abs(total - 1) > 1e-3)
    throw Error("scores sum to " + std::to_string(total) + ", not 1 (give softmax scores)");
  for (const int t : s.truth) {
    if (t < 0 || size_t(t) >= s.scores.size()) throw Error("truth index " + std::to_string(t) + " out of range");
  }
  if (need_truth && (!s.has_truth || s.truth.empty())) throw Error("a calibration line needs a non-empty truth");
}

std::vector<ScoreLine> ReadScoreLines(const std::filesystem::path& path, bool need_truth) {
  const std::string text = ReadFileToString(path, size_t(1) << 31);
  std::istringstream lines(text);
  std::string line;
  std::vector<ScoreLine> out;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    ScoreLine s;
    try {
      const auto j = nlohmann::json::parse(line);
      s.scores = j.at("scores").get<std::vector<double>>();
      if (j.contains("truth")) {
        s.truth = JsonIntegersAt<int>(j, "truth");
        s.has_truth = true;
      }
    } catch (const nlohmann::json::exception& e) {
      throw FileError(where, std::string("not a score line {\"scores\": [...], \"truth\": [...]}: ") + e.what());
    }
    try {
      CheckScoreLine(s, need_truth);
    } catch (const Error& e) {
      throw FileError(where, e.what());
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace openplace
