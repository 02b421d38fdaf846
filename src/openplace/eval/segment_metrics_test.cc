#include "openplace/eval/segment_metrics.h"

#include <gtest/gtest.h>

namespace openplace {
namespace {

GridSpec Spec(int w, int h) {
  GridSpec s;
  s.width = w;
  s.height = h;
  s.cell_m = 0.1;
  return s;
}

void Fill(LabelGrid& g, int x0, int y0, int x1, int y1, int id) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) g.at(x, y) = id;
}

TEST(SegmentMetrics, PerfectPredictionScoresOne) {
  LabelGrid t(Spec(20, 10), 0);
  Fill(t, 0, 0, 10, 10, 1);
  Fill(t, 10, 0, 20, 10, 2);
  LabelGrid p = t;
  for (int& v : p.data) v = v ? v + 10 : 0;  // ids need not agree
  const SegmentMetrics m = EvaluateLabels(p, t, {{11, 0.9}, {12, 0.8}});
  EXPECT_DOUBLE_EQ(m.ap50, 1.0);
  EXPECT_DOUBLE_EQ(m.f1_50, 1.0);
  EXPECT_DOUBLE_EQ(m.miou, 1.0);
  EXPECT_DOUBLE_EQ(m.area_precision, 1.0);
  EXPECT_DOUBLE_EQ(m.area_recall, 1.0);
}

// Truth: two 10x10 rooms. Prediction: one segment covering both (merge).
TEST(SegmentMetrics, UnderSegmentationKnownAnswers) {
  LabelGrid t(Spec(20, 10), 0);
  Fill(t, 0, 0, 10, 10, 1);
  Fill(t, 10, 0, 20, 10, 2);
  LabelGrid p(Spec(20, 10), 0);
  Fill(p, 0, 0, 20, 10, 1);
  const SegmentMetrics m = EvaluateLabels(p, t, {{1, 1.0}});
  // IoU of the merged segment with each room is exactly 0.5 (100/200), which
  // matches one: precision 1 up to recall 0.5, so 51 of the 101 points.
  EXPECT_DOUBLE_EQ(m.ap50, 51.0 / 101.0);
  EXPECT_EQ(m.matched50, 1);
  EXPECT_DOUBLE_EQ(m.precision50, 1.0);
  EXPECT_DOUBLE_EQ(m.recall50, 0.5);
  EXPECT_DOUBLE_EQ(m.miou, 0.25);  // (0.5 + 0) / 2
  EXPECT_DOUBLE_EQ(m.area_precision, 0.5);
  EXPECT_DOUBLE_EQ(m.area_recall, 1.0);
}

// Truth: one 20x10 room. Prediction: split into 15x10 (score 0.9) and 5x10 (0.3).
TEST(SegmentMetrics, OverSegmentationAndApInterpolation) {
  LabelGrid t(Spec(20, 10), 0);
  Fill(t, 0, 0, 20, 10, 1);
  LabelGrid p(Spec(20, 10), 0);
  Fill(p, 0, 0, 15, 10, 1);
  Fill(p, 15, 0, 20, 10, 2);
  SegmentMetrics m = EvaluateLabels(p, t, {{1, 0.9}, {2, 0.3}});
  // Ranked: TP then FP: precision 1 at recall 1 -> AP 1.
  EXPECT_DOUBLE_EQ(m.ap50, 1.0);
  EXPECT_DOUBLE_EQ(m.precision50, 0.5);
  EXPECT_DOUBLE_EQ(m.recall50, 1.0);
  EXPECT_NEAR(m.f1_50, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.miou, 0.75);
  EXPECT_DOUBLE_EQ(m.area_precision, 1.0);
  EXPECT_DOUBLE_EQ(m.area_recall, 0.75);
  // The sliver ranked first: precision 0.5 at recall 1 -> AP 0.5.
  m = EvaluateLabels(p, t, {{1, 0.3}, {2, 0.9}});
  EXPECT_DOUBLE_EQ(m.ap50, 0.5);
}

TEST(SegmentMetrics, MiouUsesTheBestAssignmentNotGreedy) {
  // Truth rooms A (x 0-10) and B (x 10-20). Prediction P1 covers x 0-14, P2 x 14-20.
  LabelGrid t(Spec(20, 1), 0);
  Fill(t, 0, 0, 10, 1, 1);
  Fill(t, 10, 0, 20, 1, 2);
  LabelGrid p(Spec(20, 1), 0);
  Fill(p, 0, 0, 14, 1, 1);
  Fill(p, 14, 0, 20, 1, 2);
  const SegmentMetrics m = EvaluateLabels(p, t, {});
  // IoU(P1,A)=10/14, IoU(P2,B)=6/10.
  EXPECT_NEAR(m.miou, 0.5 * (10.0 / 14.0 + 0.6), 1e-12);
}

TEST(SegmentMetrics, RasterizedPolygonsCoverTheirArea) {
  GridSpec s = Spec(100, 100);
  s.cell_m = 0.05;
  BuildingLayout layout;
  layout.rooms.push_back({1, 0, "a", {}, RectPolygon(0.5, 0.5, 2.5, 3.0), {}});
  layout.rooms.push_back(
      {2,
       0,
       "b",
       {},
       {Vec2(2.5, 0.5), Vec2(4.5, 0.5), Vec2(4.5, 3.0), Vec2(3.5, 3.0), Vec2(3.5, 2.0), Vec2(2.5, 2.0)},
       {}});
  const LabelGrid g = RasterizeRooms(layout, 0, s);
  size_t a = 0, b = 0;
  for (int v : g.data) (v == 1 ? a : (v == 2 ? b : a)) += v != 0;
  EXPECT_EQ(a, static_cast<size_t>(40 * 50));
  EXPECT_EQ(b, static_cast<size_t>(20 * 50 + 20 * 30));
}

}  // namespace
}  // namespace openplace
