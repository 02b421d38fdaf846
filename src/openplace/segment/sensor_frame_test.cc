#include "openplace/segment/sensor_frame.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "openplace/eval/segment_metrics.h"
#include "openplace/geometry/polygon.h"
#include "openplace/segment/segment.h"
#include "openplace/synth/synth.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

synth::SynthResult Building(uint64_t seed, int floors, bool ceiling = true) {
  synth::SynthOptions o;
  o.seed = seed;
  o.plan.floors = floors;
  o.plan.rooms_per_floor = 6;
  o.plan.open_plan_probability = 0;
  o.ceiling = ceiling;
  o.sampling.target_points = 250000;
  o.sampling.threads = 2;
  return synth::Synthesize(o);
}

// The cloud as a sensor with `up` and `metres_per_unit` would have written it.
PointCloud InSensorFrame(const PointCloud& world, const std::string& up, double metres_per_unit) {
  SensorFrame frame;
  frame.up_sign = up[0] == '-' ? -1 : 1;
  frame.up_axis = up.back() - 'x';
  frame.metres_per_unit = metres_per_unit;
  const Eigen::Matrix3f input_from_world = frame.WorldFromInput().inverse().cast<float>();
  PointCloud input = world;
  for (Eigen::Vector3f& p : input.positions) p = input_from_world * p;
  return input;
}

double F1(const PointCloud& cloud, const BuildingLayout& truth) {
  return EvaluateLayouts(SegmentPointCloud(cloud, SegmentOptions{}).layout, truth).overall.f1_50;
}

TEST(SensorFrame, EveryForcedFrameIsARotationTimesItsScaleThatTakesUpToZ) {
  for (const std::string up : {"z", "y", "x", "-z", "-y", "-x"}) {
    for (const std::string units : {"m", "cm", "mm"}) {
      SensorFrameOptions options;
      options.up = up;
      options.units = units;
      PointCloud one;
      one.positions.assign(10, Eigen::Vector3f::Zero());
      const SensorFrame frame = DetectSensorFrame(one, options);
      EXPECT_FALSE(frame.up_detected);
      EXPECT_FALSE(frame.units_detected);
      EXPECT_EQ(frame.UpName(), up);
      EXPECT_EQ(frame.UnitsName(), units);
      const Eigen::Matrix3d m = frame.WorldFromInput() / frame.metres_per_unit;
      EXPECT_TRUE((m * m.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << up;
      EXPECT_NEAR(m.determinant(), 1.0, 1e-12) << up;  // right-handed stays right-handed
      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
      axis[up.back() - 'x'] = up[0] == '-' ? -1 : 1;
      EXPECT_TRUE((m * axis).isApprox(Eigen::Vector3d::UnitZ())) << up;
    }
  }
  SensorFrameOptions bad;
  bad.up = "w";
  EXPECT_THROW(DetectSensorFrame(PointCloud{}, bad), Error);
  bad.up = "auto";
  bad.units = "inch";
  EXPECT_THROW(DetectSensorFrame(PointCloud{}, bad), Error);
}

TEST(SensorFrame, YUpMillimetreAndXUpCentimetreScansAreFoundAndSegmentLikeTheOriginal) {
  const synth::SynthResult b = Building(41, 1);
  const SensorFrame plain = DetectSensorFrame(b.cloud, {});
  EXPECT_TRUE(plain.IsIdentity()) << plain.Describe();
  EXPECT_GT(plain.storey_units, 2.0);
  EXPECT_LT(plain.storey_units, 3.5);
  const double f1 = F1(b.cloud, b.truth);
  for (const auto& [up, unit] : {std::pair{std::string("y"), 0.001}, std::pair{std::string("x"), 0.01}}) {
    PointCloud input = InSensorFrame(b.cloud, up, unit);
    const SensorFrame frame = DetectSensorFrame(input, {});
    EXPECT_EQ(frame.UpName(), up) << frame.Describe();
    EXPECT_EQ(frame.metres_per_unit, unit) << frame.Describe();
    EXPECT_TRUE(frame.up_detected && frame.units_detected);
    ApplySensorFrame(input, frame);
    for (size_t i = 0; i < input.size(); i += 997) {
      EXPECT_LT((input.positions[i] - b.cloud.positions[i]).norm(), 1e-3) << i;
    }
    EXPECT_NEAR(F1(input, b.truth), f1, 0.02) << up;
    EXPECT_NE(frame.Describe().find("detected from a storey"), std::string::npos) << frame.Describe();
  }
}

TEST(SensorFrame, TwoStoreysTiltedFiveDegreesStayZUpInMetres) {
  const synth::SynthResult b = Building(42, 2);
  PointCloud tilted = b.cloud;
  const Eigen::Matrix3f tilt = Eigen::AngleAxisf(5.0f * 3.14159265f / 180, Eigen::Vector3f::UnitX()).toRotationMatrix();
  for (Eigen::Vector3f& p : tilted.positions) p = tilt * p;
  const SensorFrame frame = DetectSensorFrame(tilted, {});
  EXPECT_EQ(frame.UpName(), "z") << frame.Describe();
  EXPECT_EQ(frame.metres_per_unit, 1.0) << frame.Describe();
  // Segment levels it: the tilt is found and the rooms are as good.
  const Segmentation seg = SegmentPointCloud(tilted, SegmentOptions{});
  EXPECT_NEAR(seg.split.tilt_deg, 5.0, 0.5);
  EXPECT_EQ(seg.layout.floors.size(), 2u);
}

TEST(SensorFrame, AScanWithoutCeilingAndAScanOfOneRoomSegment) {
  const synth::SynthResult open = Building(43, 1, /*ceiling=*/false);
  const SensorFrame frame = DetectSensorFrame(open.cloud, {});
  EXPECT_EQ(frame.UpName(), "z");
  EXPECT_EQ(frame.metres_per_unit, 1.0);
  EXPECT_GE(F1(open.cloud, open.truth), 0.7);

  // One room of a building, cut out with 0.3 m around its outline (walls
  // and a bit of the doorways).
  const synth::SynthResult b = Building(44, 1);
  const RoomInfo* largest = nullptr;
  for (const RoomInfo& r : b.truth.rooms) {
    if (!largest || std::abs(SignedArea(r.polygon)) > std::abs(SignedArea(largest->polygon))) largest = &r;
  }
  ASSERT_NE(largest, nullptr);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Vec2& v : largest->polygon) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  PointCloud room = b.cloud;
  std::vector<bool> keep(room.size());
  for (size_t i = 0; i < room.size(); ++i) {
    const Eigen::Vector3f& p = room.positions[i];
    keep[i] = p.x() > lo.x() - 0.3 && p.x() < hi.x() + 0.3 && p.y() > lo.y() - 0.3 && p.y() < hi.y() + 0.3;
  }
  room.Filter(keep);
  EXPECT_TRUE(DetectSensorFrame(room, {}).IsIdentity());
  const Segmentation seg = SegmentPointCloud(room, SegmentOptions{});
  ASSERT_GE(seg.layout.rooms.size(), 1u);
  BuildingLayout truth = b.truth;
  truth.rooms = {*largest};
  const LayoutEvaluation e = EvaluateLayouts(seg.layout, truth);
  EXPECT_EQ(e.overall.matched50, 1);
  EXPECT_GE(e.overall.miou, 0.7);
}

}  // namespace
}  // namespace openplace
