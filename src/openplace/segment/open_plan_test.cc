#include "openplace/segment/open_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "openplace/eval/segment_metrics.h"
#include "openplace/segment/segment.h"
#include "openplace/synth/catalogue.h"
#include "openplace/synth/synth.h"

namespace openplace {
namespace {

// What the tests' rooms hold (a small catalogue of expected counts).
RoomContents SmallContents() {
  RoomContents c;
  c.expected_count["kitchen"] = {{"stove", 1}, {"refrigerator", 1}, {"counter", 2}, {"sink", 1}};
  c.expected_count["dining room"] = {{"dining table", 1}, {"chair", 5}, {"cabinet", 0.5}};
  c.expected_count["living room"] = {{"sofa", 1}, {"coffee table", 0.9}, {"tv", 1}};
  c.expected_count["bedroom"] = {{"bed", 1}, {"wardrobe", 0.9}, {"desk", 0.3}, {"office chair", 0.3}};
  c.expected_count["office"] = {{"desk", 1.5}, {"office chair", 1}, {"bookshelf", 0.7}};
  return c;
}

// One region of 8 x 4 m (cells of 0.1 m from the origin) and the points of
// the objects placed in it: each object a block of points with its class and
// its own instance id.
struct Scene {
  std::vector<Eigen::Vector3f> positions;
  PointCloud labelled;
  DetectedRegions regions;
  FloorBand band;
  Scene() {
    GridSpec spec{0, 0, 0.1, 84, 44};
    regions.labels = LabelGrid(spec, 0);
    for (int y = 2; y < 42; ++y) {
      for (int x = 2; x < 82; ++x) regions.labels.at(x, y) = 1;
    }
    regions.scores = {0.9};
    band.z_floor = 0;
    band.z_ceiling = 2.8;
    // Walls and floor are labelled too, and are no object of the contents.
    AddObject("wall", 0.25, 0.25, 7.9, 0.3, 2.5);
    AddObject("floor", 4.0, 2.0, 3.0, 1.5, 0.0);
  }
  void AddObject(const std::string& cls, double x, double y, double half_x, double half_y, double z) {
    int label = -1;
    for (const auto& [id, name] : labelled.class_names)
      if (name == cls) label = id;
    if (label < 0) {
      label = int(labelled.class_names.size());
      labelled.class_names[label] = cls;
    }
    const int instance = next_instance++;
    // Points 0.04 m apart or closer, as a scan's are.
    const int nx = int(std::ceil(2 * half_x / 0.04)) + 1, ny = int(std::ceil(2 * half_y / 0.04)) + 1;
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        positions.emplace_back(float(x - half_x + 2 * half_x * i / (nx - 1)),
                               float(y - half_y + 2 * half_y * j / (ny - 1)), float(z + 0.1 * ((i + j) % 3)));
        labelled.labels.push_back(label);
        labelled.instances.push_back(instance);
      }
    }
  }
  int next_instance = 1;
};

// A kitchen along the left wall and a dining table with its chairs on the right.
Scene OpenPlanKitchen() {
  Scene s;
  s.AddObject("stove", 0.6, 1.0, 0.3, 0.3, 0.5);
  s.AddObject("refrigerator", 0.6, 2.0, 0.35, 0.35, 0.9);
  s.AddObject("counter", 0.6, 3.0, 0.3, 0.4, 0.5);
  s.AddObject("sink", 1.6, 0.6, 0.4, 0.3, 0.8);
  s.AddObject("counter", 2.6, 0.6, 0.4, 0.3, 0.5);
  s.AddObject("dining table", 6.0, 2.0, 0.8, 0.5, 0.7);
  for (const double x : {5.3, 6.0, 6.7}) {
    s.AddObject("chair", x, 1.2, 0.15, 0.15, 0.4);
    s.AddObject("chair", x, 2.8, 0.15, 0.15, 0.4);
  }
  s.AddObject("cabinet", 7.5, 3.6, 0.3, 0.2, 0.6);
  return s;
}

TEST(OpenPlan, AKitchenAndADiningAreaInOneRegionAreSplitThroughTheGapBetweenThem) {
  Scene s = OpenPlanKitchen();
  const auto splits = SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), {}, s.regions);
  ASSERT_EQ(splits.size(), 1u);
  const OpenPlanSplit& split = splits[0];
  EXPECT_EQ(split.axis, 0);
  // The kitchen ends at x = 3.0, the chairs begin at x = 5.15: the line is the middle of the gap.
  EXPECT_NEAR(split.line_m, 4.075, 0.01);
  EXPECT_EQ(split.type_a, "kitchen");
  EXPECT_EQ(split.type_b, "dining room");
  EXPECT_EQ(split.objects_a, 5);
  EXPECT_EQ(split.objects_b, 8);
  EXPECT_GT(split.gain_nats, 10);
  ASSERT_EQ(s.regions.scores.size(), 2u);
  EXPECT_DOUBLE_EQ(s.regions.scores[1], 0.9);
  // Every cell of the region is on the side of its centre, nothing else moved.
  for (int y = 0; y < s.regions.labels.spec.height; ++y) {
    for (int x = 0; x < s.regions.labels.spec.width; ++x) {
      const bool inside = x >= 2 && x < 82 && y >= 2 && y < 42;
      const int want = !inside ? 0 : (x + 0.5) * 0.1 < split.line_m ? 1 : 2;
      ASSERT_EQ(s.regions.labels.at(x, y), want) << x << ", " << y;
    }
  }
}

TEST(OpenPlan, WithoutInstanceIdsObjectsAreTheConnectedCellsOfOneClass) {
  Scene s = OpenPlanKitchen();
  s.labelled.instances.clear();
  const auto splits = SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), {}, s.regions);
  ASSERT_EQ(splits.size(), 1u);
  EXPECT_EQ(splits[0].axis, 0);
  EXPECT_NEAR(splits[0].line_m, 4.075, 0.01);
  EXPECT_EQ(splits[0].type_b, "dining room");
  // The chairs stand 0.4 m apart (four cells of 0.1 m): each is its own object.
  EXPECT_EQ(splits[0].objects_b, 8);
  // A negative instance id means "not annotated": those points are grouped by cells too.
  Scene unannotated = OpenPlanKitchen();
  unannotated.labelled.instances.assign(unannotated.positions.size(), -1);
  const auto again = SplitOpenPlanRegions(unannotated.positions, unannotated.labelled, unannotated.band,
                                          SmallContents(), {}, unannotated.regions);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_NEAR(again[0].line_m, splits[0].line_m, 1e-9);
  EXPECT_EQ(again[0].objects_b, 8);
}

TEST(OpenPlan, ABedroomWithADeskStaysOneRoom) {
  Scene s;
  s.AddObject("bed", 1.5, 2.0, 1.0, 0.8, 0.4);
  s.AddObject("wardrobe", 0.5, 3.6, 0.4, 0.3, 1.0);
  s.AddObject("desk", 6.5, 0.6, 0.6, 0.3, 0.7);
  s.AddObject("office chair", 6.5, 1.2, 0.25, 0.25, 0.4);
  const DetectedRegions before = s.regions;
  EXPECT_TRUE(SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), {}, s.regions).empty());
  EXPECT_EQ(s.regions.labels.data, before.labels.data);
  // What keeps it whole is that offices are no open-plan type: the desk and
  // its chair alone look more like an office than like a bedroom's corner.
  OpenPlanOptions any;
  any.types = {"bedroom", "office"};
  const auto splits = SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), any, s.regions);
  ASSERT_EQ(splits.size(), 1u);
  EXPECT_EQ(splits[0].type_b, "office");
}

TEST(OpenPlan, NothingIsSplitWithoutContentsLabelsOrWhenOff) {
  Scene s = OpenPlanKitchen();
  EXPECT_TRUE(SplitOpenPlanRegions(s.positions, s.labelled, s.band, {}, {}, s.regions).empty());
  OpenPlanOptions off;
  off.enabled = false;
  EXPECT_TRUE(SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), off, s.regions).empty());
  PointCloud unlabelled;
  EXPECT_TRUE(SplitOpenPlanRegions(s.positions, unlabelled, s.band, SmallContents(), {}, s.regions).empty());
  // A side narrower than the options allow: no split.
  OpenPlanOptions deep;
  deep.min_part_width_m = 4.5;
  EXPECT_TRUE(SplitOpenPlanRegions(s.positions, s.labelled, s.band, SmallContents(), deep, s.regions).empty());
  EXPECT_EQ(s.regions.scores.size(), 1u);
}

// The generator's catalogue as RoomContents (what the front ends pass).
RoomContents Catalogue() {
  RoomContents c;
  for (const std::string& type : RoomTypes()) {
    for (const synth::FurnitureRule& rule : synth::FurnitureRules(type))
      c.expected_count[type][rule.category] += rule.probability * 0.5 * (rule.min_count + rule.max_count);
  }
  return c;
}

TEST(OpenPlan, SegmentingALabelledScanFindsBothRoomsOfAnOpenPlanKitchen) {
  // Seed 603's ground floor: an open-plan kitchen and dining room, one region to the detector.
  synth::SynthOptions o;
  o.seed = 603;
  o.plan.floors = 2;
  o.sampling.threads = 2;
  const synth::SynthResult b = synth::Synthesize(o);
  int open = 0;
  for (const DoorInfo& d : b.truth.doors) open += d.open;
  ASSERT_GE(open, 1);
  SegmentOptions whole;
  whole.detector_kind = DetectorKind::kGeometric;
  SegmentOptions split = whole;
  split.room_contents = Catalogue();
  const Segmentation a = SegmentPointCloud(b.cloud, whole);
  const Segmentation c = SegmentPointCloud(b.cloud, split);
  EXPECT_EQ(c.layout.rooms.size(), a.layout.rooms.size() + size_t(open));
  const LayoutEvaluation before = EvaluateLayouts(a.layout, b.truth);
  const LayoutEvaluation after = EvaluateLayouts(c.layout, b.truth);
  EXPECT_EQ(after.overall.matched50, before.overall.matched50 + 2 * open);
  EXPECT_GT(after.overall.miou, before.overall.miou);
  // The same scan without labels is segmented as before.
  PointCloud unlabelled = b.cloud;
  unlabelled.labels.clear();
  unlabelled.instances.clear();
  EXPECT_EQ(SegmentPointCloud(unlabelled, split).layout.rooms.size(), a.layout.rooms.size());
}

}  // namespace
}  // namespace openplace
