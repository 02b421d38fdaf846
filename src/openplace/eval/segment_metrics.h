#pragma once
// Room segmentation metrics on label rasters (0 = no room). See
// docs/SEGMENTATION.md for definitions.
#include <map>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/segment/grid.h"

namespace openplace {

struct SegmentMetrics {
  int predicted = 0, truth = 0;
  double ap50 = 0;                                  // COCO-style 101-point interpolated AP at IoU >= 0.5, by score
  double precision50 = 0, recall50 = 0, f1_50 = 0;  // one-to-one matches at IoU >= 0.5
  double miou = 0;                             // Hungarian matching on IoU, mean over truth rooms (0 when unmatched)
  double area_precision = 0, area_recall = 0;  // Bormann et al. 2016, averaged per segment / per room
  int matched50 = 0;
};

// Truth and prediction on the same grid; scores[i] ranks predicted id i
// (missing ids score 0).
SegmentMetrics EvaluateLabels(const LabelGrid& pred, const LabelGrid& truth, const std::map<int, double>& scores);

// Averages of several floors or maps (each metric the plain mean).
SegmentMetrics MeanMetrics(const std::vector<SegmentMetrics>& items);

// Rasterises the rooms of `floor` of a layout on `spec`.
LabelGrid RasterizeRooms(const BuildingLayout& layout, int floor, const GridSpec& spec);

// Rooms of an ipa-style ground-truth image: grey > 250 is room interior,
// 8-connected components of at least min_pixels (row 0 at the top).
LabelGrid TruthFromSegmentationImage(const std::string& path, const GridSpec& spec, int min_pixels = 400);

struct LayoutEvaluation {
  std::vector<std::pair<int, SegmentMetrics>> floors;  // truth floor index -> metrics
  SegmentMetrics overall;                              // mean over floors
};
// Each predicted floor (which carries its grid) is matched to the truth floor
// with the nearest z_floor; truth floors without a prediction score zero.
LayoutEvaluation EvaluateLayouts(const BuildingLayout& pred, const BuildingLayout& truth);

}  // namespace openplace
