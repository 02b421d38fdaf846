#include "openplace/snap/snap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "openplace/synth/synth.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

TEST(Cameras, SitOnTheInscribedEllipseAtMidHeightFacingTheCentre) {
  const Polygon2 room = RectPolygon(0, 0, 8, 4);  // box centre (4, 2), semi-axes 4 and 2
  CameraPlacementOptions options;
  options.clearance_m = 0;  // no shrinking: the Eq. (4) positions themselves
  const RoomCameras cams = PlaceCameras(room, 0.0, 3.0, {}, options);
  ASSERT_EQ(cams.cameras.size(), 12u);
  int on_ellipse = 0;
  for (const CameraPose& c : cams.cameras) {
    const double x = (c.position.x() - 4) / 4, y = (c.position.y() - 2) / 2;
    // The four axis ends touch the outline and are nudged inward along their ray.
    if (!c.moved) {
      EXPECT_NEAR(x * x + y * y, 1, 1e-9);
      ++on_ellipse;
    } else {
      EXPECT_GT(x * x + y * y, 0.85);
    }
    EXPECT_NEAR(c.position.z(), 1.5, 1e-12);
    const Eigen::Vector3d to_centre = (Eigen::Vector3d(4, 2, 1.5) - c.position).normalized();
    if (!c.moved) {
      EXPECT_NEAR(c.forward.dot(to_centre), 1, 1e-9);
    }
    EXPECT_NEAR(c.forward.z(), 0, 1e-12);
  }
  EXPECT_GE(on_ellipse, 8);
  // Evenly spaced in angle: camera 2 of 12 is at theta = 60 degrees.
  EXPECT_NEAR(cams.cameras[2].position.x(), 4 + 4 * std::cos(M_PI / 3), 1e-9);
  EXPECT_NEAR(cams.cameras[2].position.y(), 2 + 2 * std::sin(M_PI / 3), 1e-9);
}

TEST(Cameras, BlockedCamerasMoveInwardUntilFree) {
  const Polygon2 room = RectPolygon(0, 0, 6, 4);
  CameraPlacementOptions options;
  options.clearance_m = 0.3;
  // Furniture: everything with x > 4.5 is blocked.
  const RoomCameras cams = PlaceCameras(
      room, 0.0, 2.6, [](const Vec2& p) { return p.x() > 4.5; }, options);
  int moved = 0;
  for (const CameraPose& c : cams.cameras) {
    const Vec2 p(c.position.x(), c.position.y());
    EXPECT_TRUE(PointInPolygon(room, p));
    EXPECT_GE(DistanceToBoundary(room, p), 0.3 - 1e-9);
    EXPECT_LE(p.x(), 4.5 + 1e-9);
    moved += c.moved;
  }
  EXPECT_GT(moved, 0);
  EXPECT_EQ(cams.moved, moved);
  // Nowhere free: every camera ends at the centre, said in the result.
  const RoomCameras stuck = PlaceCameras(
      room, 0, 2.6, [](const Vec2&) { return true; }, options);
  EXPECT_EQ(stuck.at_center, 12);
}

TEST(Cameras, AnLShapedRoomLooksAtAPointInsideIt) {
  const Polygon2 l = {{0, 0}, {6, 0}, {6, 1.5}, {1.5, 1.5}, {1.5, 6}, {0, 6}};
  const RoomCameras cams = PlaceCameras(l, 0, 2.5, {}, {});
  EXPECT_TRUE(PointInPolygon(l, cams.center));
  for (const CameraPose& c : cams.cameras) EXPECT_TRUE(PointInPolygon(l, Vec2(c.position.x(), c.position.y())));
}

// A wall of points at x = 3 (y in [-2, 2], z in [0, 3]) and a smaller one at x = 2.
RenderPoints TwoWalls() {
  RenderPoints pts;
  for (double y = -2; y <= 2; y += 0.01) {
    for (double z = 0; z <= 3; z += 0.01) {
      pts.positions.emplace_back(3.0f, float(y), float(z));
      pts.labels.push_back(1);
      pts.colors.push_back({200, 0, 0});
      if (std::abs(y) < 0.3 && z > 1.2 && z < 1.8) {
        pts.positions.emplace_back(2.0f, float(y), float(z));
        pts.labels.push_back(7);
        pts.colors.push_back({0, 0, 200});
      }
    }
  }
  return pts;
}

TEST(Render, ProjectsWithTheZBufferAndKnownGeometry) {
  const RenderPoints pts = TwoWalls();
  CameraPose cam;
  cam.position = {0, 0, 1.5};
  cam.forward = {1, 0, 0};
  cam.width = cam.height = 101;
  cam.fov_deg = 90;
  const View v = RenderView(pts, cam, RenderOptions{}, 0.01);
  ASSERT_EQ(v.rgb.width, 101);
  ASSERT_EQ(v.labels.size(), size_t(101 * 101));
  const auto at = [&](int x, int y) { return size_t(y) * 101 + x; };
  // The centre pixel sees the near wall (depth 2, class 7, blue), not the far one.
  EXPECT_EQ(v.labels[at(50, 50)], 7);
  EXPECT_NEAR(v.depth_m[at(50, 50)], 2.0, 0.01);
  EXPECT_EQ(v.rgb.at(50, 50, 2), 200);
  // Off the near wall: the far wall at depth 3 (view-axis depth).
  EXPECT_EQ(v.labels[at(50, 30)], 1);
  EXPECT_NEAR(v.depth_m[at(50, 30)], 3.0, 0.01);
  // Focal length 50.5 px at 90 degrees: y = -0.3 on the near wall (depth 2) lands
  // at column 50.5 + 50.5 * 0.3 / 2 ~ 58 (x right = -y world when looking along +x).
  EXPECT_EQ(v.labels[at(56, 50)], 7);
  EXPECT_EQ(v.labels[at(60, 50)], 1);
  // Above the far wall's top (z = 3 at depth 3 -> row 50.5 - 50.5 * 1.5 / 3 ~ 25): background.
  EXPECT_EQ(v.labels[at(50, 20)], -1);
  EXPECT_EQ(v.depth_m[at(50, 20)], 0);
  EXPECT_EQ(v.rgb.at(50, 20, 0), 128);
}

TEST(Render, SplatsGrowWithNearnessAndCloseHoles) {
  // A sparse grid of points (5 cm) that would leave holes with 1-pixel splats.
  RenderPoints pts;
  for (double y = -1; y <= 1; y += 0.05) {
    for (double z = 0.5; z <= 2.5; z += 0.05) pts.positions.emplace_back(1.5f, float(y), float(z));
  }
  CameraPose cam;
  cam.position = {0, 0, 1.5};
  cam.width = cam.height = 200;
  RenderOptions options;
  const View v = RenderView(pts, cam, options, 0.05);
  int empty = 0;
  for (int y = 80; y < 120; ++y) {
    for (int x = 80; x < 120; ++x) empty += v.depth_m[size_t(y) * 200 + x] == 0;
  }
  EXPECT_EQ(empty, 0);
  EXPECT_TRUE(v.labels.empty());  // no labels in, no label image out
}

TEST(Render, EstimatesSpacingAndDropsIsolatedPoints) {
  RenderPoints pts = TwoWalls();
  EXPECT_NEAR(EstimatePointSpacing(pts.positions), 0.01, 0.004);
  const size_t before = pts.size();
  pts.positions.emplace_back(1.0f, 0.0f, 1.0f);  // a stray outlier in the air
  pts.labels.push_back(0);
  pts.colors.push_back({});
  EXPECT_EQ(RemoveSparsePoints(pts), 1u);
  EXPECT_EQ(pts.size(), before);
  EXPECT_EQ(pts.labels.size(), before);
}

TEST(Snap, EveryRoomOfASyntheticBuildingGetsItsViews) {
  synth::SynthOptions o;
  o.seed = 5;
  o.plan.rooms_per_floor = 5;
  o.sampling.target_points = 300000;
  const synth::SynthResult scene = synth::Synthesize(o);
  SnapOptions options;
  options.cameras.views = 4;
  options.cameras.width = options.cameras.height = 64;
  std::set<int> seen;
  const auto wall = [&] {
    for (const auto& [id, name] : scene.cloud.class_names)
      if (name == "wall") return id;
    return -1;
  }();
  RoomPointIndex index(scene.cloud, scene.truth, options.room_margin_m, options.z_margin_m);
  SnapRooms(scene.cloud, scene.truth, options, [&](RoomSnapshots&& room) {
    seen.insert(room.room_id);
    ASSERT_EQ(room.views.size(), 4u);
    const RoomInfo* info = scene.truth.FindRoom(room.room_id);
    // Its points lie within the grown polygon (grid cells are 0.1 m).
    for (const auto& p : index.Gather(*info).positions) {
      const Vec2 q(p.x(), p.y());
      ASSERT_TRUE(PointInPolygon(info->polygon, q) ||
                  DistanceToBoundary(info->polygon, q) < options.room_margin_m + 0.15);
    }
    size_t wall_pixels = 0, labelled = 0;
    for (const View& v : room.views) {
      ASSERT_EQ(v.labels.size(), size_t(64 * 64));
      ASSERT_NE(v.class_names, nullptr);
      for (const int32_t l : v.labels) {
        labelled += l >= 0;
        wall_pixels += l == wall;
      }
    }
    EXPECT_GT(labelled, size_t(4 * 64 * 64) / 2) << "room " << room.room_id;  // the room fills the views
    EXPECT_GT(wall_pixels, 0u);                                               // its walls show
  });
  EXPECT_EQ(seen.size(), scene.truth.rooms.size());
  const auto dir = testing_util::ScratchDir();
  SnapRooms(scene.cloud, scene.truth, options, [&](RoomSnapshots&& room) {
    if (room.room_id == 1) WriteSnapshots(dir, room);
  });
  EXPECT_TRUE(std::filesystem::exists(dir / "room1_view0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "room1_view3_depth.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "room1_view3_labels.png"));
  const Image16 depth = ReadPngGray16(dir / "room1_view0_depth.png");
  EXPECT_EQ(depth.width, 64);
  options.cameras.views = 0;
  EXPECT_THROW(SnapRooms(scene.cloud, scene.truth, options, [](RoomSnapshots&&) {}), Error);
}

}  // namespace
}  // namespace openplace
