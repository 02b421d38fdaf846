#pragma once
// Score files of `openplace conformal`: one JSON object a line,
// {"scores": [softmax scores of the candidates], "truth": [right indices]}.
#include <filesystem>
#include <vector>

namespace openplace {

struct ScoreLine {
  std::vector<double> scores;  // finite, non-negative, summing to 1 (within 1e-3)
  std::vector<int> truth;      // indices into scores
  bool has_truth = false;
};

// Throws Error when the scores are not a distribution, a truth index is out
// of range, or (with `need_truth`) the truth is empty.
void CheckScoreLine(const ScoreLine& line, bool need_truth);

// Every non-blank line of `path`. Throws FileError naming the file and line
// for a line that is not such an object, scores that are not a distribution,
// a truth index out of range, or (with `need_truth`) a line without truth.
std::vector<ScoreLine> ReadScoreLines(const std::filesystem::path& path, bool need_truth);

}  // namespace openplace
