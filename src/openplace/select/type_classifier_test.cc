#include "openplace/select/type_classifier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "openplace/util/error.h"

namespace openplace {
namespace {

const std::vector<std::string> kTypes = {"kitchen", "bathroom", "bedroom"};

// Instructions around one random direction per type (some name two types),
// and the types' base rows near the same directions.
struct Bank {
  std::vector<Instruction> instructions;
  EmbeddingMatrix embedded, base, centres;
};

Bank MakeBank(int per_type, float noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> gauss;
  const int dim = 48;
  Bank b;
  b.centres = EmbeddingMatrix(3, dim);
  for (int t = 0; t < 3; ++t) {
    for (int d = 0; d < dim; ++d) b.centres(t, d) = gauss(rng);
    b.centres.row(t).normalize();
  }
  std::vector<Eigen::VectorXf> rows;
  for (int t = 0; t < 3; ++t) {
    for (int i = 0; i < per_type; ++i) {
      Eigen::VectorXf v = b.centres.row(t).transpose();
      Instruction q;
      q.room_types = {kTypes[size_t(t)]};
      if (i % 5 == 0) {  // names a second type and lies between them
        v += b.centres.row((t + 1) % 3).transpose();
        q.room_types.push_back(kTypes[size_t((t + 1) % 3)]);
      }
      for (int d = 0; d < dim; ++d) v[d] += noise * gauss(rng);
      q.text = "instruction " + std::to_string(b.instructions.size());
      b.instructions.push_back(q);
      rows.push_back(v);
    }
  }
  b.embedded = EmbeddingMatrix(Eigen::Index(rows.size()), dim);
  for (size_t i = 0; i < rows.size(); ++i) b.embedded.row(Eigen::Index(i)) = rows[i].transpose();
  b.base = b.centres;
  return b;
}

TEST(TypeClassifier, ReachesTheMinimumOfItsObjective) {
  const Bank b = MakeBank(12, 0.3f, 3);
  TypeClassifierOptions options;
  const TypeTexts texts = FitTypeClassifier(b.instructions, b.embedded, kTypes, b.base, options);
  ASSERT_EQ(texts.rows.rows(), 3);
  ASSERT_EQ(texts.type, (std::vector<int>{0, 1, 2}));
  // The gradient of the objective, computed here in the weights' own space
  // (not the kernel form the fit runs in), vanishes at the fit.
  const Eigen::MatrixXd w = texts.rows.cast<double>();
  Eigen::MatrixXd gradient = Eigen::MatrixXd::Zero(w.rows(), w.cols());
  double total = 0;
  const auto add = [&](Eigen::VectorXd x, Eigen::VectorXd y, double weight) {
    x.normalize();
    Eigen::VectorXd z = w * x;
    z = (z.array() - z.maxCoeff()).exp().matrix();
    z /= z.sum();
    gradient += weight * (z - y) * x.transpose();
    total += weight;
  };
  for (size_t q = 0; q < b.instructions.size(); ++q) {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(3);
    for (const auto& name : b.instructions[q].room_types)
      y[std::find(kTypes.begin(), kTypes.end(), name) - kTypes.begin()] = 1;
    add(b.embedded.row(Eigen::Index(q)).transpose().cast<double>(), y / y.sum(), 1.0);
  }
  for (int t = 0; t < 3; ++t)
    add(b.base.row(t).transpose().cast<double>(), Eigen::VectorXd::Unit(3, t), options.base_weight);
  gradient = gradient / total + w / (options.inverse_l2 * total);
  EXPECT_LT(gradient.norm(), 1e-4 * std::max(1.0, w.norm())) << gradient.norm();
  // A lighter penalty gives larger weights (sharper logits).
  TypeClassifierOptions lighter = options;
  lighter.inverse_l2 = 300;
  EXPECT_GT(FitTypeClassifier(b.instructions, b.embedded, kTypes, b.base, lighter).rows.norm(), w.norm());
}

TEST(TypeClassifier, TypesNewInstructionsAndLeavesExcludedOnesOut) {
  const Bank b = MakeBank(10, 0.4f, 7);
  const TypeTexts texts = FitTypeClassifier(b.instructions, b.embedded, kTypes, b.base);
  std::mt19937 rng(11);
  std::normal_distribution<float> gauss;
  int right = 0, total = 0;
  for (int t = 0; t < 3; ++t) {
    for (int i = 0; i < 20; ++i) {  // new instructions around the centres
      Eigen::VectorXf v = b.centres.row(t).transpose();
      for (Eigen::Index d = 0; d < v.size(); ++d) v[d] += 0.15f * gauss(rng);
      const std::vector<double> logits = TypeCosines(texts, v.normalized(), 3);
      right += std::max_element(logits.begin(), logits.end()) - logits.begin() == t;
      ++total;
    }
  }
  EXPECT_GE(right, total - 2);
  // Excluding instructions is fitting without them.
  std::vector<bool> exclude(b.instructions.size(), false);
  std::vector<Instruction> kept;
  EmbeddingMatrix kept_rows(0, b.embedded.cols());
  for (size_t q = 0; q < b.instructions.size(); ++q) {
    exclude[q] = q % 3 == 1;
    if (exclude[q]) continue;
    kept.push_back(b.instructions[q]);
    kept_rows.conservativeResize(kept_rows.rows() + 1, Eigen::NoChange);
    kept_rows.row(kept_rows.rows() - 1) = b.embedded.row(Eigen::Index(q));
  }
  const TypeTexts without = FitTypeClassifier(b.instructions, b.embedded, kTypes, b.base, {}, exclude);
  const TypeTexts fitted_on_kept = FitTypeClassifier(kept, kept_rows, kTypes, b.base);
  EXPECT_LT((without.rows - fitted_on_kept.rows).norm(), 1e-4 * without.rows.norm());
  const std::vector<TypeTexts> folds = CrossFitTypeClassifiers(b.instructions, b.embedded, kTypes, b.base, 3);
  ASSERT_EQ(folds.size(), 3u);
  EXPECT_LT((folds[1].rows - without.rows).norm(), 1e-4 * without.rows.norm());
  EXPECT_THROW(FitTypeClassifier({}, EmbeddingMatrix(0, 48), kTypes, EmbeddingMatrix::Zero(3, 48)), Error);
}

}  // namespace
}  // namespace openplace
