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
#include <nlohmann/json_fwd.hpp>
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

// Whether a layout says where its doors are: its metadata "openings" names
// how they were found ("lintels" for segmented scans, "img_partition" for
// CubiCasa plans; "none" says they were not), or, without it, it lists a door.
// A 2D map's rooms and a plan without doors do not.
bool LayoutKnowsOpenings(const BuildingLayout& layout);
// Whether a layout lists a door (open-plan connections are not doors).
bool ListsDoors(const BuildingLayout& layout);

// Names of the features, in the order RoomShapeFeatures returns them.
const std::vector<std::string>& RoomShapeFeatureNames();

// One feature vector per room of `layout`, in layout order. Rooms are
// compared with the other rooms of their floor only.
std::vector<std::vector<double>> RoomShapeFeatures(const BuildingLayout& layout, const RoomShapeOptions& options = {});

// Per room of `layout` (layout order), the indices of its neighbours: the
// rooms of its floor along whose outline at least min_contact_m of its own
// outline runs within contact_m (the `neighbours` feature counts them).
std::vector<std::vector<size_t>> RoomNeighbours(const BuildingLayout& layout, const RoomShapeOptions& options = {});

// Names of a prior's context inputs for the types `types`: per type t, in
// this order, the mean, the largest and the sum over a room's neighbours of
// their first-stage P(t | shape) ("neighbours_mean:t", "neighbours_max:t",
// "neighbours_sum:t"); 0 for a room without neighbours.
std::vector<std::string> RoomContextFeatureNames(const std::vector<std::string>& types);

// The prior's vocabulary: the nine room types of the instruction bank plus
// "other" (balconies, stairs, garages, ...). Maps any type name into it.
std::string ShapePriorType(const std::string& type);

// A trained model: gradient-boosted regression trees (one per class and
// round, as scikit-learn's GradientBoostingClassifier) or multinomial
// logistic regression, over a subset of the features named in the file.
// A prior may have a second, context stage (stacking): a model over the
// room's features followed by RoomContextFeatureNames(types()), which reads
// what the first stage says about the room's neighbours (a small room beside
// bedrooms is more likely a closet than one beside a kitchen).
class RoomShapePrior {
 public:
  // Throws FileError naming the file and the problem.
  static RoomShapePrior Load(const std::filesystem::path& path);

  const std::vector<std::string>& types() const { return types_; }
  // "room_shape/<hash of the file>": maps and calibrations record it.
  const std::string& identity() const { return identity_; }
  bool has_context() const { return context_.has_value(); }
  // A first stage that also reads the doors ("openings" in the file), used
  // for rooms whose layout knows its openings (the openings_known feature).
  bool has_openings() const { return openings_.has_value(); }

  // P(type | features) of the first stage, in types() order; sums to 1.
  std::vector<double> Probabilities(const std::vector<double>& features) const;
  // P(type | shape and neighbours) of every room of a layout, in types()
  // order: `features` from RoomShapeFeatures, `neighbours` from
  // RoomNeighbours. Without a context stage, the first stage's.
  std::vector<std::vector<double>> RoomProbabilities(const std::vector<std::vector<double>>& features,
                                                     const std::vector<std::vector<size_t>>& neighbours) const;
  // The same from the layout itself.
  std::vector<std::vector<double>> RoomProbabilities(const BuildingLayout& layout,
                                                     const RoomShapeOptions& options = {}) const;

 private:
  struct Tree {
    int cls = 0;
    std::vector<int> feature, left, right;
    std::vector<double> threshold, value;
  };
  // One stage: its inputs are inputs[feature_index[j]] of the vector it is given.
  struct Model {
    std::vector<int> feature_index;
    std::vector<bool> log1p;  // per model input
    bool trees = true;
    double learning_rate = 1;
    std::vector<double> init;  // trees: initial raw score per class
    std::vector<Tree> forest;
    std::vector<double> mean, scale, intercept;  // logistic
    std::vector<std::vector<double>> coef;       // logistic: class x input
    std::vector<double> Probabilities(const std::vector<double>& inputs) const;
  };
  // A stage's "features", "transform" and "model", its features named in `known`.
  static Model ParseModel(const nlohmann::json& stage, const std::vector<std::string>& known, size_t classes);

  std::vector<std::string> types_;
  Model stage_;
  std::optional<Model> openings_;
  std::optional<Model> context_;
  std::string identity_;
};

}  // namespace openplace
