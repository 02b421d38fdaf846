#include "openplace/select/type_classifier.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "openplace/util/error.h"

namespace openplace {

void TypeClassifierOptions::Check() const {
  Require(std::isfinite(inverse_l2) && inverse_l2 > 0, "type classifier: inverse_l2 must be > 0");
  Require(std::isfinite(base_weight) && base_weight >= 0, "type classifier: base_weight must be >= 0");
  Require(iterations >= 1 && iterations <= 1000000, "type classifier: iterations must be 1 to 1,000,000");
}

namespace {

// The training samples: unit-length inputs, soft targets, weights.
struct Samples {
  std::vector<Eigen::VectorXf> inputs;
  std::vector<Eigen::VectorXd> targets;
  std::vector<double> weights;
  void Add(const Eigen::VectorXf& x, Eigen::VectorXd y, double w) {
    const float norm = x.norm();
    if (!(norm > 0) || w <= 0) return;
    inputs.push_back(x / norm);
    targets.push_back(std::move(y));
    weights.push_back(w);
  }
};

Samples Gather(const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded,
               const std::vector<std::string>& vocabulary, const EmbeddingMatrix& base, double base_weight,
               const std::vector<bool>& exclude) {
  const Eigen::Index types = Eigen::Index(vocabulary.size());
  Samples s;
  for (size_t q = 0; q < instructions.size(); ++q) {
    if (q < exclude.size() && exclude[q]) continue;
    Eigen::VectorXd y = Eigen::VectorXd::Zero(types);
    for (const std::string& wanted : instructions[q].room_types) {
      const auto it = std::find(vocabulary.begin(), vocabulary.end(), wanted);
      if (it != vocabulary.end()) y[it - vocabulary.begin()] = 1;
    }
    if (y.sum() == 0) continue;
    s.Add(embedded.row(Eigen::Index(q)).transpose(), y / y.sum(), 1.0);
  }
  for (Eigen::Index t = 0; t < types; ++t) {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(types);
    y[t] = 1;
    s.Add(base.row(t).transpose(), y, base_weight);
  }
  return s;
}

// The largest eigenvalue of the symmetric positive semi-definite k.
double LargestEigenvalue(const Eigen::MatrixXd& k) {
  Eigen::VectorXd v = Eigen::VectorXd::Ones(k.rows()).normalized();
  double value = 0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::VectorXd next = k * v;
    value = next.norm();
    if (value == 0) return 0;
    v = next / value;
  }
  return value;
}

void SoftmaxRows(Eigen::MatrixXd& z) {
  for (Eigen::Index i = 0; i < z.rows(); ++i) {
    z.row(i).array() -= z.row(i).maxCoeff();
    z.row(i) = z.row(i).array().exp().matrix();
    z.row(i) /= z.row(i).sum();
  }
}

}  // namespace

TypeTexts FitTypeClassifier(const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded,
                            const std::vector<std::string>& vocabulary, const EmbeddingMatrix& base,
                            const TypeClassifierOptions& options, const std::vector<bool>& exclude) {
  options.Check();
  Require(embedded.rows() == Eigen::Index(instructions.size()), "type classifier: one embedding per instruction");
  Require(base.rows() == Eigen::Index(vocabulary.size()) && (base.rows() == 0 || base.cols() == embedded.cols()),
          "type classifier: one base row per vocabulary type, of the instructions' dimension");
  const Samples s = Gather(instructions, embedded, vocabulary, base, options.base_weight, exclude);
  Require(!s.inputs.empty(), "type classifier: no instruction names a vocabulary type");
  const Eigen::Index n = Eigen::Index(s.inputs.size()), types = Eigen::Index(vocabulary.size());
  const Eigen::Index dim = s.inputs.front().size();
  Eigen::MatrixXf x(n, dim);
  Eigen::MatrixXd y(n, types);
  Eigen::VectorXd w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x.row(i) = s.inputs[size_t(i)].transpose();
    y.row(i) = s.targets[size_t(i)].transpose();
    w[i] = s.weights[size_t(i)];
  }
  // Minimises (1 / S) sum_i w_i CE(y_i, softmax(W x_i)) + (lambda / 2) |W|^2
  // with S = sum_i w_i and lambda = 1 / (C S). Its minimiser lies in the span
  // of the inputs, W = alpha^T X, so the descent runs on alpha (samples x
  // types) with the kernel K = X X^T: a step on alpha is the same step on W,
  // at a cost that does not grow with the embedding's dimension.
  const Eigen::MatrixXd k = (x * x.transpose()).cast<double>();
  const double total = w.sum(), lambda = 1.0 / (options.inverse_l2 * total);
  // Lipschitz constant of the gradient: the softmax's Hessian is at most 1/2.
  const double lipschitz = 0.5 * w.maxCoeff() * LargestEigenvalue(k) / total + lambda;
  Eigen::MatrixXd alpha = Eigen::MatrixXd::Zero(n, types), ahead = alpha;
  for (int it = 1; it <= options.iterations; ++it) {
    Eigen::MatrixXd p = k * ahead;
    SoftmaxRows(p);
    const Eigen::MatrixXd gradient = (w / total).asDiagonal() * (p - y) + lambda * ahead;
    const Eigen::MatrixXd next = ahead - gradient / lipschitz;
    ahead = next + (double(it - 1) / double(it + 2)) * (next - alpha);  // Nesterov's momentum
    alpha = next;
  }
  TypeTexts out;
  out.rows = (alpha.transpose().cast<float>() * x);
  for (Eigen::Index t = 0; t < types; ++t) {
    out.type.push_back(int(t));
    out.instruction.push_back(-1);
  }
  return out;
}

std::vector<TypeTexts> CrossFitTypeClassifiers(const std::vector<Instruction>& instructions,
                                               const EmbeddingMatrix& embedded,
                                               const std::vector<std::string>& vocabulary, const EmbeddingMatrix& base,
                                               int folds, const TypeClassifierOptions& options) {
  Require(folds >= 2, "type classifier: cross-fitting needs at least 2 folds");
  std::vector<TypeTexts> out;
  for (int f = 0; f < folds; ++f) {
    std::vector<bool> exclude(instructions.size());
    for (size_t q = 0; q < instructions.size(); ++q) exclude[q] = int(q % size_t(folds)) == f;
    out.push_back(FitTypeClassifier(instructions, embedded, vocabulary, base, options, exclude));
  }
  return out;
}

}  // namespace openplace
