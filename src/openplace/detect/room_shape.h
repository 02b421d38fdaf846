#pragma once
// Room evidence that needs no labels: features of a room's polygon and of its
// place in its floor, and a room-shape prior P(type | shape) learned from
// real typed floor plans (tools/train_room_shape.py writes the model file,
// data/priors/room_shape.json; docs/DETECTION.md describes features and model).
//
// The same code computes the features for training (`openplace features`
// over imported plans) and at run time (rooms of a segmented scan or map),
// so the model sees one definition of every feature.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "openplace/io/layout.h"

namespace openplace {

struct RoomShapeOptions {
  double contact_m = 0.5;       // boundaries nearer than this are shared (a wall's thickness and then some)
  double min_contact_m = 0.5;   // rooms sharing at least this much boundary are neighbours
  double sample_step_m = 0.1;   // boundary sampling step
  double raster_cell_m = 0.05;  // cell of the distance transform (inscribed radius, half width)
  void Check() const;
};

// Names of the features, in the order RoomShapeFeatures returns them.
const std::vector<std::string>& RoomShapeFeatureNames();

// One feature vector per room of `layout`, in layout order. Rooms are
// compared with the other rooms of their floor only.
std::vector<std::vector<double>> RoomShapeFeatures(const BuildingLayout& layout, const RoomShapeOptions& options = {});

// The prior's vocabulary: the nine room types of the instruction bank plus
// "other" (balconies, stairs, garages, ...). Maps any type name into it.
std::string ShapePriorType(const std::string& type);

// A trained model: gradient-boosted regression trees (one per class and
// round, as scikit-learn's GradientBoostingClassifier) or multinomial
// logistic regression, over a subset of the features named in the file.
class RoomShapePrior {
 public:
  // Throws FileError naming the file and the problem.
  static RoomShapePrior Load(const std::filesystem::path& path);

  const std::vector<std::string>& types() const { return types_; }
  // "room_shape/<hash of the file>": maps and calibrations record it.
  const std::string& identity() const { return identity_; }
  // P(type | features), in types() order; sums to 1.
  std::vector<double> Probabilities(const std::vector<double>& features) const;

 private:
  struct Tree {
    int cls = 0;
    std::vector<int> feature, left, right;
    std::vector<double> threshold, value;
  };
  std::vector<std::string> types_;
  std::vector<int> feature_index_;  // model input j = RoomShapeFeatures()[feature_index_[j]]
  std::vector<bool> log1p_;         // per model input
  bool trees_ = true;
  double learning_rate_ = 1;
  std::vector<double> init_;  // trees: initial raw score per class
  std::vector<Tree> forest_;
  std::vector<double> mean_, scale_, intercept_;  // logistic
  std::vector<std::vector<double>> coef_;         // logistic: class x input
  std::string identity_;
};

}  // namespace openplace
