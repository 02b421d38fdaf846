#pragma once
// Open-plan rooms split by what they hold (docs/SEGMENTATION.md, "Open-plan
// rooms"). A kitchen and a dining room with no wall between them are one
// region to every detector: the maps have no boundary to find. A labelled
// scan still tells them apart: the stove, counters and refrigerator stand in
// one part, the dining table and its chairs in the other. This step reads the
// labelled objects of each region and splits the region along a straight,
// axis-aligned line through a gap between its objects when two room types,
// one on each side, explain the objects much better than any one type does.
//
// The objects are scored with a multinomial model of what rooms of each type
// hold (RoomContents: expected object counts per type, e.g. the synthetic
// generator's furniture catalogue, add-alpha smoothed):
//   L(objects | t) = sum_o log P(class_o | t)
//   gain = max_{a != b} [L(side A | a) + L(side B | b)] - max_t L(all | t)
// where a and b must be types that share open-plan spaces (kitchen, dining
// room, living room): bedrooms, bathrooms and offices have doors, so a desk
// beside a bed is a bedroom's desk, not a second room.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "openplace/io/point_cloud.h"
#include "openplace/segment/floors.h"
#include "openplace/segment/region_detector.h"

namespace openplace {

// What rooms of each type hold: per room type, the expected number of objects
// of each class (class names as the point labels name them, any case).
struct RoomContents {
  std::map<std::string, std::map<std::string, double>> expected_count;
  bool empty() const { return expected_count.empty(); }
};

struct OpenPlanOptions {
  bool enabled = true;  // off: regions stay as the detector found them
  // Types that share open-plan spaces; a split gives each side one of them.
  std::vector<std::string> types = {"kitchen", "dining room", "living room"};
  // Log-likelihood gain (nats) a split must bring. Measured on 16 two-floor
  // synthetic buildings (seeds 601-616), 15 one-floor ones (201-215), 20 R2V
  // and 20 CubiCasa scans: every true open-plan pair that held objects on both
  // sides gained 2.4 or more, every other region at most 0.8.
  double min_gain_nats = 1.5;
  double smoothing = 0.05;        // pseudo-count added to every class of every type
  double min_part_area_m2 = 5.0;  // each side at least this large ...
  double min_part_width_m = 1.8;  // ... and this deep across the line
  double min_height_m = 0.05;     // object points: above the floor by this ...
  double max_height_m = 2.0;      // ... up to this (no ceiling, no lamps hanging from it)
  int min_object_points = 20;     // fewer points than this are no object
  // Points without an instance id (or with a negative one) join into
  // objects as connected cells of this size and one class.
  double object_cell_m = 0.1;
  void Check() const;
};

struct OpenPlanSplit {
  int region = 0;      // the split region (detector label) ...
  int new_region = 0;  // ... and the label its second side got
  int axis = 0;        // 0: the line is x = line_m, 1: y = line_m
  double line_m = 0;
  std::string type_a, type_b;  // what each side holds most like (side A: below the line)
  double gain_nats = 0;
  int objects_a = 0, objects_b = 0;
};

// The points of `labelled` whose class the contents know, in order: what
// SplitOpenPlanRegions reads. Gathered once per cloud, they spare every floor
// a pass over all its points. Empty when the split is off or cannot run.
std::vector<uint32_t> OpenPlanCandidates(const PointCloud& labelled, const RoomContents& contents,
                                         const OpenPlanOptions& options);

// Splits the regions of one floor in place (labels; a split region's second
// side gets a new label, at the end, with the region's score). `positions`
// are the points in the frame of `regions.labels` (the leveled cloud);
// `labelled` gives their labels, instances and class names (the same points,
// in the same order); `candidates`, when given, are OpenPlanCandidates of the
// same cloud, contents and options. Does nothing without labels or contents.
std::vector<OpenPlanSplit> SplitOpenPlanRegions(const std::vector<Eigen::Vector3f>& positions,
                                                const PointCloud& labelled, const FloorBand& band,
                                                const RoomContents& contents, const OpenPlanOptions& options,
                                                DetectedRegions& regions,
                                                const std::vector<uint32_t>* candidates = nullptr);

}  // namespace openplace
