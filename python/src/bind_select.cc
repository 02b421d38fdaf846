// select: conformal prediction sets on given scores (what `openplace
// conformal` computes from score files), on NumPy arrays or lists.
#include "common.h"
#include "openplace/select/conformal.h"
#include "openplace/select/score_lines.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace::python {

namespace {

// Rows of scores: a 2D array (every sample the same number of candidates) or
// a list of sequences (ragged: buildings with different room counts).
std::vector<std::vector<double>> ScoreRows(const py::object& rows, const char* name) {
  std::vector<std::vector<double>> out;
  try {
    out = rows.cast<std::vector<std::vector<double>>>();
  } catch (const py::cast_error&) {
    throw Error(std::string("conformal: ") + name + " must be a 2D array or a list of lists of numbers");
  }
  return out;
}

// Truth per sample: a 1D integer array (one right index each) or a list of
// lists of indices.
std::vector<std::vector<int>> TruthRows(const py::object& truth, const char* name) {
  if (py::isinstance<py::array>(truth) && truth.cast<py::array>().ndim() == 1) {
    std::vector<std::vector<int>> out;
    for (const long v : truth.cast<std::vector<long>>()) out.push_back({int(v)});
    return out;
  }
  try {
    std::vector<std::vector<int>> out;
    for (const py::handle item : truth) {
      if (py::isinstance<py::int_>(item)) {
        out.push_back({item.cast<int>()});
      } else {
        out.push_back(item.cast<std::vector<int>>());
      }
    }
    return out;
  } catch (const py::cast_error&) {
    throw Error(std::string("conformal: ") + name + " must be indices: a 1D integer array or a list of lists");
  }
}

}  // namespace

void BindSelect(py::module_& m) {
  m.def(
      "_conformal",
      [](py::object cal_scores, py::object cal_truth, py::object test_scores, double alpha,
         const std::string& method_name, const std::string& coverage_name, const std::string& sets_name, uint64_t seed,
         double lambda, int k_reg, py::object test_truth) {
        const ConformalMethod method = ParseConformalMethod(method_name);
        const Coverage coverage = ParseCoverage(coverage_name);
        const SetKind kind = sets_name.empty() ? SetKind::kConservative : ParseSetKind(sets_name);
        Require(alpha > 0 && alpha < 1, "conformal: alpha must be in (0, 1)");
        Require(lambda >= 0 && k_reg >= 0, "conformal: lambda and k_reg must be >= 0");
        const RapsParams raps{lambda, k_reg};
        std::vector<ScoreLine> cal, test;
        if (method != ConformalMethod::kTop1) {
          const auto scores = ScoreRows(cal_scores, "cal_scores");
          const auto truth = TruthRows(cal_truth, "cal_truth");
          Require(scores.size() == truth.size(), "conformal: cal_scores has " + std::to_string(scores.size()) +
                                                     " samples, cal_truth " + std::to_string(truth.size()));
          for (size_t i = 0; i < scores.size(); ++i) cal.push_back({scores[i], truth[i], true});
        }
        for (auto& row : ScoreRows(test_scores, "test_scores")) test.push_back({std::move(row), {}, false});
        if (!test_truth.is_none()) {
          const auto truth = TruthRows(test_truth, "test_truth");
          Require(truth.size() == test.size(), "conformal: test_truth has " + std::to_string(truth.size()) +
                                                   " samples, test_scores " + std::to_string(test.size()));
          for (size_t i = 0; i < test.size(); ++i) test[i].truth = truth[i], test[i].has_truth = true;
        }
        for (size_t i = 0; i < cal.size(); ++i) {
          try {
            CheckScoreLine(cal[i], true);
          } catch (const Error& e) {
            throw Error("conformal: calibration sample " + std::to_string(i) + ": " + e.what());
          }
        }
        for (size_t i = 0; i < test.size(); ++i) {
          try {
            CheckScoreLine(test[i], false);
          } catch (const Error& e) {
            throw Error("conformal: test sample " + std::to_string(i) + ": " + e.what());
          }
        }
        // The same draws of u as `openplace conformal --seed`.
        std::vector<double> nonconformity;
        for (size_t i = 0; i < cal.size(); ++i) {
          nonconformity.push_back(
              Nonconformity(method, cal[i].scores, cal[i].truth, coverage, kind, UniformFromSeed(seed, i), raps));
        }
        const double q_hat = method == ConformalMethod::kTop1 ? 0 : ConformalQuantile(nonconformity, alpha);
        py::list sets;
        size_t covered = 0;
        double total = 0;
        for (size_t i = 0; i < test.size(); ++i) {
          const auto set = PredictionSet(method, test[i].scores, q_hat, kind, UniformFromSeed(seed ^ 0x7E57, i), raps);
          if (test[i].has_truth) covered += Covers(set, test[i].truth, coverage);
          total += double(set.size());
          sets.append(py::cast(set));
        }
        py::dict out;
        out["method"] = ConformalMethodName(method);
        out["coverage_mode"] = CoverageName(coverage);
        out["alpha"] = alpha;
        out["q_hat"] = std::isfinite(q_hat) ? py::cast(q_hat) : py::none();
        out["sets"] = sets;
        out["calibration_samples"] = cal.size();
        out["mean_set_size"] = test.empty() ? 0.0 : total / double(test.size());
        if (!test_truth.is_none()) out["coverage"] = test.empty() ? 0.0 : double(covered) / double(test.size());
        return out;
      },
      py::arg("cal_scores"), py::arg("cal_truth"), py::arg("test_scores"), py::arg("alpha"), py::arg("method"),
      py::arg("coverage"), py::arg("sets"), py::arg("seed"), py::arg("lam"), py::arg("k_reg"), py::arg("test_truth"));
}

}  // namespace openplace::python
