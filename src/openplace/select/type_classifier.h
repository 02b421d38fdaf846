#pragma once
// Which room types an instruction asks for, learned from the instruction
// bank: a multinomial logistic regression on the encoder's text embeddings
// (docs/SELECTION.md, "Typing instructions"). Its weight rows are TypeTexts
// whose dot product with an instruction is the type's logit, so the rest of
// the scoring (P(t | instruction) = softmax(instruction_scale * row . text))
// reads them like the prototypes.
#include <vector>

#include "openplace/detect/instructions.h"
#include "openplace/encode/encoder.h"
#include "openplace/select/scoring.h"

namespace openplace {

struct TypeClassifierOptions {
  // scikit-learn's C: the cross-entropy summed over the (weighted) samples
  // against half the squared norm of the weights. 30 was best of 1-100 by
  // 4-fold cross-validation on the bank (typing 0.840 against 0.810 for the
  // prototypes; mean log-likelihood -0.51 against -0.61).
  double inverse_l2 = 30;
  // Weight, as a sample, of each type's base row (its name and, when given,
  // the objects such rooms hold), beside the bank's instructions (weight 1).
  double base_weight = 2;
  int iterations = 3000;  // accelerated gradient steps
  void Check() const;
};

// Fits the classifier on `instructions` (embedded: their embeddings, one row
// each; an instruction with k named types is a sample of target 1/k on each)
// and on `base` (vocabulary types x dimension: each type's name-and-objects
// embedding, zero rows skipped), leaving out the instructions whose
// `exclude` entry is true (empty: none). Rows of the result: one per
// vocabulary type. Throws Error without any sample.
TypeTexts FitTypeClassifier(const std::vector<Instruction>& instructions, const EmbeddingMatrix& embedded,
                            const std::vector<std::string>& vocabulary, const EmbeddingMatrix& base,
                            const TypeClassifierOptions& options = {}, const std::vector<bool>& exclude = {});

// Cross-fitted classifiers for calibration samples: result[f] is fitted
// without the instructions of fold f (those with index q, q mod folds == f),
// and types them, so that no instruction is typed by weights that saw it.
std::vector<TypeTexts> CrossFitTypeClassifiers(const std::vector<Instruction>& instructions,
                                               const EmbeddingMatrix& embedded,
                                               const std::vector<std::string>& vocabulary, const EmbeddingMatrix& base,
                                               int folds, const TypeClassifierOptions& options = {});

}  // namespace openplace
