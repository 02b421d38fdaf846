#pragma once
// Room-type classification metrics (the paper's Table 2): rooms matched to
// ground truth at IoU >= 0.5, then precision, recall, support-weighted F1 and
// mAP of the predicted types. Definitions in docs/DETECTION.md.
#include <string>
#include <vector>

#include "openplace/detect/map.h"
#include "openplace/io/layout.h"

namespace openplace {

struct RoomMatch {
  int pred_id = 0, truth_id = 0;
  double iou = 0;
};

// One-to-one matching (Hungarian on IoU) per floor, floors paired by the
// nearest z_floor (within 1 m); pairs below min_iou are dropped. IoU on a
// raster of cell_m.
std::vector<RoomMatch> MatchRooms(const BuildingLayout& pred, const BuildingLayout& truth, double min_iou = 0.5,
                                  double cell_m = 0.05);

struct ClassifyItem {
  std::vector<std::string> truth_types;  // a room of an open plan may have several; first = primary
  std::vector<double> probabilities;     // per vocabulary type
};

struct TypeMetrics {
  std::string type;
  int support = 0;  // rooms whose truth includes the type
  double precision = 0, recall = 0, f1 = 0;
  double ap = 0;  // average precision of the type's probability as a ranking (0 without positives)
};

struct ClassifyMetrics {
  int rooms = 0;
  double accuracy = 0;
  double precision = 0, recall = 0, f1 = 0;  // support-weighted means over types
  double map = 0;                            // mean AP over types with support > 0
  std::vector<TypeMetrics> per_type;
  // confusion[t][p]: rooms of truth type t predicted as p; the last row is
  // for truth types outside the vocabulary.
  std::vector<std::vector<int>> confusion;
};

// A prediction is the most probable type (ties: the first); it is correct
// when it is any of the room's truth types, and then counts for that type.
ClassifyMetrics EvaluateClassification(const std::vector<std::string>& types, const std::vector<ClassifyItem>& items);

// A map's rooms matched to the truth and typed over `types`: the stored
// probabilities when `types` is the map's vocabulary, else recomputed from
// the stored embeddings with `encoder` (which must have the map's identity).
// Truth rooms without a type are left out; *matched receives the count.
ClassifyMetrics EvaluateMapClassification(const BuildingMap& map, const BuildingLayout& truth,
                                          const std::vector<std::string>& types, const Encoder* encoder,
                                          double min_iou = 0.5, int* matched = nullptr);
// The items (matched rooms with their truth types and probabilities).
std::vector<ClassifyItem> MapClassificationItems(const BuildingMap& map, const BuildingLayout& truth,
                                                 const std::vector<std::string>& types, const Encoder* encoder,
                                                 double min_iou = 0.5);

}  // namespace openplace
