#include "openplace/eval/classify_metrics.h"

#include <gtest/gtest.h>

namespace openplace {
namespace {

TEST(Classify, KnownAnswerMetrics) {
  const std::vector<std::string> types = {"kitchen", "bedroom", "bathroom"};
  // Four rooms: two kitchens (one right), a bedroom (right), a bathroom
  // predicted kitchen; one room of an out-of-vocabulary type.
  const std::vector<ClassifyItem> items = {
      {{"kitchen"}, {0.7, 0.2, 0.1}},  {{"kitchen"}, {0.2, 0.5, 0.3}}, {{"bedroom"}, {0.1, 0.8, 0.1}},
      {{"bathroom"}, {0.6, 0.1, 0.3}}, {{"garage"}, {0.3, 0.3, 0.4}},
  };
  const ClassifyMetrics m = EvaluateClassification(types, items);
  EXPECT_EQ(m.rooms, 5);
  EXPECT_DOUBLE_EQ(m.accuracy, 2.0 / 5);
  // kitchen: predicted 2 (rooms 0, 3), right 1; support 2 -> P 0.5, R 0.5.
  EXPECT_DOUBLE_EQ(m.per_type[0].precision, 0.5);
  EXPECT_DOUBLE_EQ(m.per_type[0].recall, 0.5);
  // bedroom: predicted 2 (rooms 1, 2), right 1; support 1 -> P 0.5, R 1, F1 2/3.
  EXPECT_DOUBLE_EQ(m.per_type[1].precision, 0.5);
  EXPECT_DOUBLE_EQ(m.per_type[1].recall, 1.0);
  EXPECT_NEAR(m.per_type[1].f1, 2.0 / 3, 1e-12);
  // bathroom: predicted once (the garage), never right.
  EXPECT_DOUBLE_EQ(m.per_type[2].precision, 0.0);
  EXPECT_EQ(m.per_type[2].support, 1);
  // Support-weighted over the 4 in-vocabulary rooms.
  EXPECT_NEAR(m.precision, (0.5 * 2 + 0.5 * 1 + 0 * 1) / 4, 1e-12);
  EXPECT_NEAR(m.recall, (0.5 * 2 + 1 * 1 + 0) / 4, 1e-12);
  // AP of kitchen: ranking by p(kitchen) = rooms 0 (pos), 3, 4, 1 (pos), 2 -> (1/1 + 2/4) / 2.
  EXPECT_NEAR(m.per_type[0].ap, 0.75, 1e-12);
  // AP of bedroom: room 2 ranks first -> 1.
  EXPECT_NEAR(m.per_type[1].ap, 1.0, 1e-12);
  // AP of bathroom: p = .1 .3 .1 .3 .4 -> order 4, 1, 3(pos) -> 1/3.
  EXPECT_NEAR(m.per_type[2].ap, 1.0 / 3, 1e-12);
  EXPECT_NEAR(m.map, (0.75 + 1 + 1.0 / 3) / 3, 1e-12);
  // Confusion: rows truth, columns predicted; the last row is out of vocabulary.
  EXPECT_EQ(m.confusion[0], (std::vector<int>{1, 1, 0}));
  EXPECT_EQ(m.confusion[2], (std::vector<int>{1, 0, 0}));
  EXPECT_EQ(m.confusion[3], (std::vector<int>{0, 0, 1}));
}

TEST(Classify, AnOpenPlanRoomIsRightForAnyOfItsTypes) {
  const std::vector<std::string> types = {"kitchen", "dining room"};
  const ClassifyMetrics m = EvaluateClassification(types, {{{"kitchen", "dining room"}, {0.4, 0.6}}});
  EXPECT_DOUBLE_EQ(m.accuracy, 1.0);
  EXPECT_EQ(m.confusion[1][1], 1);
}

TEST(Classify, MatchRoomsPairsByIoU) {
  BuildingLayout truth, pred;
  truth.floors.push_back({0, 0.0, 2.7, {}});
  pred.floors.push_back({0, 0.05, 2.7, {}});
  truth.rooms.push_back({1, 0, "kitchen", {}, RectPolygon(0, 0, 4, 4), {}});
  truth.rooms.push_back({2, 0, "bedroom", {}, RectPolygon(4, 0, 8, 4), {}});
  pred.rooms.push_back({7, 0, "", {}, RectPolygon(4.2, 0, 8, 4), {}});  // IoU 0.95 with room 2
  pred.rooms.push_back({8, 0, "", {}, RectPolygon(0, 0, 1.5, 4), {}});  // IoU 0.375 with room 1: dropped
  const auto matches = MatchRooms(pred, truth, 0.5, 0.05);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].pred_id, 7);
  EXPECT_EQ(matches[0].truth_id, 2);
  EXPECT_NEAR(matches[0].iou, 0.95, 0.01);
  EXPECT_EQ(MatchRooms(pred, truth, 0.3, 0.05).size(), 2u);
}

}  // namespace
}  // namespace openplace
