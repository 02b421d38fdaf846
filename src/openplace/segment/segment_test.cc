#include "openplace/segment/segment.h"
#include "openplace/segment/doors.h"

#include <gtest/gtest.h>

#include "openplace/testing/test_util.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "openplace/eval/segment_metrics.h"
#include "openplace/io/png.h"
#include "openplace/segment/overlay.h"
#include "openplace/segment/polygonize.h"
#include "openplace/segment/region_detector.h"
#include "openplace/synth/synth.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

fs::path Scratch() { return testing_util::ScratchDir(); }

// The defaults as the front ends give them: with the shipped region network
// of the source tree (the library reads only the paths it is given).
SegmentOptions ShippedDefaults() {
  SegmentOptions o;
  const fs::path net = fs::path(OPENPLACE_SOURCE_DIR) / "data" / "models" / "region_net" / "model.safetensors";
  if (fs::exists(net)) o.region_model = net.string();
  return o;
}

synth::SynthResult Building(uint64_t seed, int floors, int rooms, uint64_t points) {
  synth::SynthOptions o;
  o.seed = seed;
  o.plan.floors = floors;
  o.plan.rooms_per_floor = rooms;
  o.plan.open_plan_probability = 0;  // two truth rooms without a wall are not separable by geometry
  o.sampling.target_points = points;
  o.sampling.threads = 2;
  return synth::Synthesize(o);
}

TEST(Maps, FillHolesFillsSmallHolesOnlyUnderTheLimit) {
  // A 30 x 20 ring of cells around a 2 x 2 gap (under furniture) and a 10 x 6 one (a courtyard).
  GridSpec spec{0, 0, 0.5, 40, 30};
  Grid<uint8_t> mask(spec, 0);
  for (int y = 5; y < 25; ++y) {
    for (int x = 5; x < 35; ++x) mask.at(x, y) = 1;
  }
  for (int y = 8; y < 10; ++y) {
    for (int x = 8; x < 10; ++x) mask.at(x, y) = 0;
  }
  for (int y = 12; y < 18; ++y) {
    for (int x = 15; x < 25; ++x) mask.at(x, y) = 0;
  }
  const Grid<uint8_t> all = FillHoles(mask), limited = FillHoles(mask, 10);
  EXPECT_EQ(all.at(8, 8), 1);
  EXPECT_EQ(all.at(20, 15), 1);
  EXPECT_EQ(limited.at(8, 8), 1);    // 4 cells: filled
  EXPECT_EQ(limited.at(20, 15), 0);  // 60 cells: stays open
  EXPECT_EQ(limited.at(2, 2), 0);    // the outside never fills
  size_t filled = 0;
  for (uint8_t v : limited.data) filled += v;
  EXPECT_EQ(filled, size_t(30 * 20 - 60));
}

TEST(Maps, WallPointDensityIsThePointWeightedMedianOverTheCellsSideAndHeight) {
  // 10 wall cells of 100 points hold 1,000 of the 1,100 points; 100 stray
  // cells of one point do not move the median.
  GridSpec spec{0, 0, 0.05, 20, 20};
  Grid<uint32_t> counts(spec, 0);
  for (int i = 0; i < 10; ++i) counts.at(i, 0) = 100;
  for (int i = 0; i < 100; ++i) counts.at(i % 20, 1 + i / 20) = 1;
  EXPECT_DOUBLE_EQ(WallPointDensity(counts, 2.0), 100 / (0.05 * 2.0));
  EXPECT_EQ(WallPointDensity(Grid<uint32_t>(spec, 0), 2.0), 0.0);
}

TEST(Maps, BorderMapDoesNotDependOnTheScansDensity) {
  // The same building scanned with 12x the points: occupancy is computed
  // from points thinned to the same wall density, so Eq. 1 keeps slices in
  // both and the border maps agree. Without the thinning the denser scan
  // fills every slice past S / delta_t and its border map is empty.
  const synth::SynthResult sparse = Building(31, 1, 6, 250000), dense = Building(31, 1, 6, 3000000);
  const MapOptions options;
  const FloorMaps a = ComputeFloorMaps(sparse.cloud, SplitFloors(sparse.cloud, {}).floors.at(0), options);
  const FloorMaps b = ComputeFloorMaps(dense.cloud, SplitFloors(dense.cloud, {}).floors.at(0), options);
  EXPECT_EQ(a.slices_nearest_kept, 0);
  EXPECT_EQ(b.slices_nearest_kept, 0);
  EXPECT_GE(a.slices_kept, options.slices / 3);
  EXPECT_GE(b.slices_kept, options.slices / 3);
  EXPECT_LE(std::abs(a.slices_kept - b.slices_kept), options.slices / 4);
  EXPECT_NEAR(b.wall_points_per_m2 / a.wall_points_per_m2, 12.0, 3.0);
  EXPECT_LT(b.occupancy_keep, 0.2);
  // The grids' bounds follow each scan's points: compare at the same place.
  const int dx = static_cast<int>(std::lround((a.spec.origin_x - b.spec.origin_x) / a.spec.cell_m));
  const int dy = static_cast<int>(std::lround((a.spec.origin_y - b.spec.origin_y) / a.spec.cell_m));
  size_t both = 0, either = 0;
  for (int y = 0; y < a.spec.height; ++y) {
    for (int x = 0; x < a.spec.width; ++x) {
      const bool in_b = b.spec.Contains(x + dx, y + dy) && b.border.at(x + dx, y + dy);
      both += a.border.at(x, y) && in_b;
      either += a.border.at(x, y) || in_b;
    }
  }
  ASSERT_GT(either, 0u);
  EXPECT_GE(static_cast<double>(both) / either, 0.7);

  MapOptions every_point;
  every_point.occupancy_points_per_m2 = 0;
  const FloorMaps c = ComputeFloorMaps(dense.cloud, SplitFloors(dense.cloud, {}).floors.at(0), every_point);
  EXPECT_EQ(c.occupancy_keep, 1.0);
  size_t in_c = 0, in_b = 0;
  for (size_t i = 0; i < c.footprint.size(); ++i) in_c += c.footprint.data[i], in_b += b.footprint.data[i];
  EXPECT_GE(in_c, in_b);                // thinning never adds occupancy
  EXPECT_GT(c.slices_nearest_kept, 0);  // every point: no slice is wall-like any more
  std::printf("slices kept: sparse %d, dense %d, dense with every point %d (nearest %d)\n", a.slices_kept,
              b.slices_kept, c.slices_kept, c.slices_nearest_kept);
}

TEST(Maps, WithNoWallLikeSliceTheNearestSlicesMakeTheBorderMap) {
  // Eq. 1's range made impossible to meet (S / 1.5 < S_k < S / 1.2 holds for
  // no slice of a normal room): the border map still has the walls.
  const synth::SynthResult b = Building(32, 1, 5, 200000);
  MapOptions options;
  options.delta_b = 1.5;
  options.delta_t = 1.2;
  const FloorMaps maps = ComputeFloorMaps(b.cloud, SplitFloors(b.cloud, {}).floors.at(0), options);
  EXPECT_EQ(maps.slices_nearest_kept, (options.slices + 3) / 4);
  EXPECT_EQ(maps.slices_kept, maps.slices_nearest_kept);
  size_t border = 0;
  for (uint8_t v : maps.border.data) border += v;
  EXPECT_GT(border, 0u);
  SegmentOptions segment;
  segment.maps = options;
  const Segmentation seg = SegmentPointCloud(b.cloud, segment);
  bool noted = false;
  for (const std::string& note : seg.notes) noted |= note.find("slices nearest") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(Overlay, SizeWallsRoomsAndLabels) {
  // A 100 x 50 cell floor at 0.05 m: one wall column splits two rooms.
  FloorMaps maps;
  maps.spec = GridSpec{0, 0, 0.05, 100, 50};
  maps.density = Grid<float>(maps.spec, 0.0f);
  maps.border = Grid<uint8_t>(maps.spec, 0);
  LabelGrid rooms(maps.spec, 0);
  for (int y = 0; y < 50; ++y) {
    for (int x = 0; x < 100; ++x) rooms.at(x, y) = x < 50 ? 1 : 2;
    maps.border.at(50, y) = 1;
  }
  OverlayInput input;
  input.maps = &maps;
  input.rooms = &rooms;
  input.labels = {{1, "1 kitchen"}, {2, "2"}};
  input.title = "floor 0";
  const Image8 image = RenderOverlay(input);
  EXPECT_EQ(image.width, 800);  // 8 px per cell: the long side reaches 800
  EXPECT_EQ(image.height, 400);
  auto pixel = [&](int x, int y) { return Rgb8{image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2)}; };
  EXPECT_EQ(pixel(50 * 8 + 4, 200), (Rgb8{80, 80, 80}));  // the wall column is grey
  EXPECT_NE(pixel(20 * 8, 100), pixel(80 * 8, 100));      // the two rooms differ in colour
  int black = 0;                                          // text drawn in room 1 (its id and type)
  for (int y = 100; y < 300; ++y)
    for (int x = 0; x < 400; ++x) black += pixel(x, y) == Rgb8{0, 0, 0};
  EXPECT_GT(black, 200);
  // A very long grid is reduced by whole cells to at most 4000 px.
  FloorMaps wide;
  wide.spec = GridSpec{0, 0, 0.05, 9000, 10};
  wide.density = Grid<float>(wide.spec, 0.0f);
  LabelGrid none(wide.spec, 0);
  input.maps = &wide;
  input.rooms = &none;
  input.labels.clear();
  const Image8 reduced = RenderOverlay(input);
  EXPECT_EQ(reduced.width, 3000);
  EXPECT_EQ(reduced.height, 4);
  // Mismatched inputs are errors, not crashes.
  input.rooms = &rooms;
  EXPECT_THROW(RenderOverlay(input), Error);
}

TEST(DistanceTransform, MatchesBruteForce) {
  GridSpec spec;
  spec.width = 23;
  spec.height = 17;
  Grid<uint8_t> mask(spec, 1);
  Rng rng(3);
  for (auto& v : mask.data) v = rng.Bernoulli(0.93);
  const Grid<float> d = DistanceTransform(mask);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      double best = 1e9;
      for (int v = 0; v < spec.height; ++v)
        for (int u = 0; u < spec.width; ++u)
          if (!mask.at(u, v)) best = std::min(best, std::hypot(u - x, v - y));
      ASSERT_NEAR(d.at(x, y), mask.at(x, y) ? best : 0.0, 1e-3) << x << "," << y;
    }
  }
}

TEST(Polygonize, TracedLShapeHasTheRegionsAreaAndRasterizesBack) {
  GridSpec spec;
  spec.width = 40;
  spec.height = 30;
  spec.cell_m = 0.1;
  spec.origin_x = 2.0;
  spec.origin_y = -1.0;
  LabelGrid labels(spec, 0);
  for (int y = 5; y < 25; ++y)
    for (int x = 5; x < 35; ++x)
      if (!(x >= 20 && y >= 15)) labels.at(x, y) = 7;
  labels.at(36, 2) = 7;  // a stray cell: not part of the largest region
  const Polygon2 poly = TraceRegion(labels, 7, 0.01);
  ASSERT_EQ(poly.size(), 6u);
  EXPECT_TRUE(IsSimple(poly));
  EXPECT_GT(SignedArea(poly), 0);
  EXPECT_NEAR(Area(poly), (30 * 20 - 15 * 10) * 0.01, 1e-9);
  LabelGrid back(spec, 0);
  RasterizePolygon(poly, 7, back);
  labels.at(36, 2) = 0;
  EXPECT_EQ(back.data, labels.data);
}

TEST(Floors, TwoStoreysAreFoundAtTheirHeights) {
  const synth::SynthResult b = Building(21, 2, 6, 300000);
  const FloorSplit split = SplitFloors(b.cloud, FloorSplitOptions{});
  ASSERT_EQ(split.floors.size(), 2u);
  for (int f = 0; f < 2; ++f) {
    EXPECT_NEAR(split.floors[f].z_floor, b.truth.floors[f].z_floor, 0.06);
    EXPECT_NEAR(split.floors[f].z_ceiling, b.truth.floors[f].z_ceiling, 0.06);
  }
  EXPECT_EQ(split.tilt_deg, 0.0);
}

TEST(Floors, WardrobeTopsAtTwoMetresAreNotTheCeiling) {
  // A 10 m x 6 m floor at z 0 and its ceiling at 2.7 m, both seen patchily (60 % of the cells), and
  // wardrobe and shelf tops at 2.0 m over a third of the area, as in a small flat of closets: the ceiling
  // is the surface above door tops (min_storey_m 2.2), not the tops at 2.0 m (with min_storey_m 2.0 it was found there,
  // about 2.0-2.06 m, on 14 of the first 30 r2v scans).
  PointCloud cloud;
  Rng rng(5);
  for (int i = 0; i < 200000; ++i) {
    const float x = float(rng.Uniform(0, 10)), y = float(rng.Uniform(0, 6));
    const double u = rng.Uniform(0, 1);
    float z;
    if (u < 0.4)
      z = 0.0f;
    else if (u < 0.7)
      z = 2.7f;
    else if (u < 0.95 && x < 3.5)
      z = 2.0f;
    else {  // the four walls, every height
      z = float(rng.Uniform(0, 2.7));
      cloud.positions.emplace_back(rng.Uniform(0, 1) < 0.5 ? x : (x < 5 ? 0.0f : 10.0f),
                                   rng.Uniform(0, 1) < 0.5 ? (y < 3 ? 0.0f : 6.0f) : y, z);
      continue;
    }
    cloud.positions.emplace_back(x, y, z);
  }
  const FloorSplit split = SplitFloors(cloud, FloorSplitOptions{});
  ASSERT_EQ(split.floors.size(), 1u);
  EXPECT_NEAR(split.floors[0].z_ceiling, 2.7, 0.06);
}

TEST(Floors, ATiltOfAFewDegreesIsLeveled) {
  synth::SynthResult b = Building(22, 1, 6, 200000);
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
  ApplyRotation(b.cloud, tilt);
  const FloorSplit split = SplitFloors(b.cloud, FloorSplitOptions{});
  EXPECT_NEAR(split.tilt_deg, 3.0, 0.3);
  ASSERT_EQ(split.floors.size(), 1u);
  EXPECT_NEAR(split.floors[0].z_ceiling - split.floors[0].z_floor,
              b.truth.floors[0].z_ceiling - b.truth.floors[0].z_floor, 0.08);
}

TEST(Segment, HarderBuildingsKeepTheirFloors) {
  // A flight of stairs on the ground floor (horizontal steps at every height
  // of the storey), a smaller upper floor, counters in open-plan kitchens,
  // corners cut at 45 degrees:
  // two floors are found each time, and the rooms hold up.
  for (int variant = 0; variant < 4; ++variant) {
    synth::SynthOptions o;
    o.seed = 77;
    o.plan.floors = 2;
    o.plan.rooms_per_floor = 7;
    o.plan.open_plan_probability = variant == 2 ? 1.0 : 0.0;
    o.sampling.target_points = 400000;
    o.sampling.threads = 2;
    o.stairs = variant == 0;
    o.upper_floor_share = variant == 1 ? 0.6 : 1.0;
    o.kitchen_counter = variant == 2;
    o.corner_chamfer_m = variant == 3 ? 1.5 : 0.0;
    const synth::SynthResult b = synth::Synthesize(o);
    int steps = 0, counters = 0;
    double last_top = 0;
    for (const ObjectInfo& obj : b.truth.objects) {
      if (obj.category == "stairs") {
        EXPECT_GT(obj.center.z() + 0.5 * obj.size.z(), last_top);  // each step higher than the last
        last_top = obj.center.z() + 0.5 * obj.size.z();
        ++steps;
      }
      counters += obj.category == "counter";
    }
    int rooms[2] = {0, 0};
    for (const RoomInfo& r : b.truth.rooms) ++rooms[r.floor];
    if (variant == 0) {
      EXPECT_GE(steps, 8);
    }
    if (variant == 1) {
      EXPECT_LT(rooms[1], rooms[0]);
    }
    if (variant == 2) {
      EXPECT_GE(counters, 1);
    }
    if (variant == 3) {
      int diagonal = 0;  // edges at 45 degrees
      for (const RoomInfo& r : b.truth.rooms) {
        for (size_t i = 0; i < r.polygon.size(); ++i) {
          const Vec2 e = r.polygon[(i + 1) % r.polygon.size()] - r.polygon[i];
          diagonal += std::abs(std::abs(e.x()) - std::abs(e.y())) < 1e-6 && e.norm() > 1;
        }
      }
      EXPECT_GE(diagonal, 4);  // up to four corners on each of two floors (where both sides are long enough)
    }
    const Segmentation seg = SegmentPointCloud(b.cloud, ShippedDefaults());
    EXPECT_EQ(seg.layout.floors.size(), 2u) << variant;
    EXPECT_GE(EvaluateLayouts(seg.layout, b.truth).overall.miou, 0.7) << variant;
  }
}

// Floors run on their own threads: the rooms, notes and pictures' grids are
// the same as one floor after the other, and in floor order.
TEST(Segment, FloorsOnThreadsGiveTheSameRoomsAsOneAfterTheOther) {
  const synth::SynthResult b = Building(31, 3, 6, 300000);
  SegmentOptions serial = ShippedDefaults();
  serial.threads = 1;
  SegmentOptions parallel = ShippedDefaults();
  parallel.threads = 3;
  const Segmentation one = SegmentPointCloud(b.cloud, serial);
  const Segmentation many = SegmentPointCloud(b.cloud, parallel);
  ASSERT_EQ(one.layout.floors.size(), 3u);
  ASSERT_EQ(many.layout.floors.size(), 3u);
  for (size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(many.layout.floors[f].index, static_cast<int>(f));
    EXPECT_EQ(one.floors[f].rooms.data, many.floors[f].rooms.data) << f;
  }
  ASSERT_EQ(one.layout.rooms.size(), many.layout.rooms.size());
  for (size_t r = 0; r < one.layout.rooms.size(); ++r) {
    EXPECT_EQ(one.layout.rooms[r].id, many.layout.rooms[r].id);
    EXPECT_EQ(one.layout.rooms[r].floor, many.layout.rooms[r].floor);
    EXPECT_EQ(one.layout.rooms[r].polygon, many.layout.rooms[r].polygon);
  }
  EXPECT_EQ(one.notes, many.notes);
  EXPECT_EQ(one.layout.metadata.dump(), many.layout.metadata.dump());
  // Room ids grow with the floor.
  for (size_t r = 1; r < many.layout.rooms.size(); ++r) {
    EXPECT_LE(many.layout.rooms[r - 1].floor, many.layout.rooms[r].floor);
  }
}

// A double-height room belongs to the floor it stands on: the ground floor
// finds it, and the storey above reads the space over it as a void, part of
// none of its rooms, while a building without one has no void.
TEST(Segment, ADoubleHeightRoomBelongsToTheFloorItStandsOn) {
  for (const bool double_height : {true, false}) {
    synth::SynthOptions o;
    o.seed = 505;
    o.plan.floors = 2;
    o.sampling.threads = 2;
    o.double_height_room = double_height;
    const synth::SynthResult b = synth::Synthesize(o);
    const Segmentation seg = SegmentPointCloud(b.cloud, ShippedDefaults());
    ASSERT_EQ(seg.layout.floors.size(), 2u);
    bool said = false;
    for (const std::string& note : seg.notes) said |= note.find("where no floor was seen") != std::string::npos;
    EXPECT_EQ(said, double_height);
    if (!double_height) continue;
    const RoomInfo* tall = nullptr;
    for (const RoomInfo& r : b.truth.rooms) {
      if (r.z_ceiling) tall = &r;
    }
    ASSERT_NE(tall, nullptr);
    ASSERT_EQ(tall->floor, 0);
    // Overlap with the tall room, counted on a 0.05 m lattice over its box.
    const Box2 box = Bounds(tall->polygon);
    const auto overlap_m2 = [&](const Polygon2& polygon) {
      int inside = 0;
      for (double y = box.min.y() + 0.025; y < box.max.y(); y += 0.05)
        for (double x = box.min.x() + 0.025; x < box.max.x(); x += 0.05)
          inside += PointInPolygon(tall->polygon, Vec2(x, y)) && PointInPolygon(polygon, Vec2(x, y));
      return inside * 0.0025;
    };
    double best_iou = 0, above_overlap = 0;
    for (const RoomInfo& r : seg.layout.rooms) {
      const double common = overlap_m2(r.polygon);
      if (r.floor == 0) best_iou = std::max(best_iou, common / (Area(r.polygon) + Area(tall->polygon) - common));
      if (r.floor == 1) above_overlap += common;
    }
    EXPECT_GE(best_iou, 0.8) << "the double-height room is a room of the ground floor";
    EXPECT_LT(above_overlap, 0.1 * Area(tall->polygon)) << "the space over it is no room of the floor above";
    EXPECT_GE(EvaluateLayouts(seg.layout, b.truth).overall.f1_50, 0.9);
  }
}

TEST(Segment, SyntheticBuildingRoomsAreFound) {
  // Three small buildings; the means sit below what bench/segment_bench
  // measures on 30 (AP50 0.85, F1 0.83, mIoU 0.78) so that the test guards
  // against breakage, not against tuning noise.
  std::vector<SegmentMetrics> with_border, density_only;
  int truth_doors = 0, found = 0, detected = 0, right = 0;
  for (uint64_t seed : {23, 24, 25}) {
    const synth::SynthResult b = Building(seed, 1, 8, 600000);
    const Segmentation seg = SegmentPointCloud(b.cloud, SegmentOptions{});
    with_border.push_back(EvaluateLayouts(seg.layout, b.truth).overall);
    // Doors between rooms, where the lintels cross the walls (within 0.5 m).
    const Vec2 offset = seg.offset_m.head<2>();
    const auto near = [](const std::vector<DoorInfo>& doors, const Vec2& p) {
      return std::any_of(doors.begin(), doors.end(), [&](const DoorInfo& d) { return (d.position - p).norm() < 0.5; });
    };
    std::vector<DoorInfo> inner;
    for (const DoorInfo& d : seg.layout.doors) {
      if (d.room_b == 0) continue;
      inner.push_back(d);
      inner.back().position += offset;
      ++detected;
      right += near(b.truth.doors, inner.back().position) ? 1 : 0;
    }
    for (const DoorInfo& d : b.truth.doors) {
      if (d.open || d.room_b == 0) continue;
      ++truth_doors;
      found += near(inner, d.position) ? 1 : 0;
    }
    EXPECT_EQ(seg.layout.metadata["openings"], "lintels");
    SegmentOptions ablation;
    ablation.detector.use_border = false;
    density_only.push_back(EvaluateLayouts(SegmentPointCloud(b.cloud, ablation).layout, b.truth).overall);
    for (const RoomInfo& r : seg.layout.rooms) {
      ASSERT_TRUE(r.score);
      EXPECT_GE(*r.score, 0.0);
      EXPECT_LE(*r.score, 1.0);
      EXPECT_GT(SignedArea(r.polygon), 0.0);
      EXPECT_TRUE(IsSimple(r.polygon));
    }
  }
  const SegmentMetrics m = MeanMetrics(with_border), a = MeanMetrics(density_only);
  EXPECT_GE(m.f1_50, 0.7) << "pred " << m.predicted << " truth " << m.truth;
  EXPECT_GE(m.miou, 0.65);
  EXPECT_GE(m.ap50, 0.7);
  // Without the border map (density only) it does worse: Eq. 1-3 matter.
  EXPECT_LT(a.miou, m.miou);
  std::printf("3 buildings: AP50 %.3f F1 %.3f mIoU %.3f (density only: mIoU %.3f)\n", m.ap50, m.f1_50, m.miou, a.miou);
  ASSERT_GT(truth_doors, 10);
  EXPECT_GE(double(found) / truth_doors, 0.8) << found << " of " << truth_doors;
  EXPECT_GE(double(right) / std::max(1, detected), 0.8) << right << " of " << detected;
  std::printf("interior doors: %d of %d found, %d of %d detected right\n", found, truth_doors, right, detected);
}

// Rooms given rather than segmented (build --rooms): their doors are found
// in the scan on the rooms drawn on each floor's grid.
TEST(DetectDoors, OfGivenRoomsInAScan) {
  const synth::SynthResult b = Building(31, 1, 7, 400000);
  BuildingLayout rooms = b.truth;
  rooms.doors.clear();
  const auto doors = DetectDoorsOfRooms(b.cloud, rooms, SegmentOptions{});
  ASSERT_TRUE(doors.has_value());
  int truth = 0, found = 0;
  for (const DoorInfo& d : b.truth.doors) {
    if (d.open || d.room_b == 0) continue;
    ++truth;
    found += std::any_of(doors->begin(), doors->end(), [&](const DoorInfo& m) {
      return std::minmax(m.room_a, m.room_b) == std::minmax(d.room_a, d.room_b) &&
             (m.position - d.position).norm() < 0.5;
    });
  }
  ASSERT_GT(truth, 3);
  EXPECT_GE(found, truth - 1) << found << " of " << truth;
}

// Hand-made floor: two rooms side by side with a wall at x = 2 m; a lintel
// line in the wall is a door, a second line on the wall's other face is the
// same door, a lintel with wall cells right beside it (a wall face behind a
// tall shelf) and a filled block (a wardrobe's top) are not doors, and a
// lintel in the outer wall is a door to the outside where the floor runs
// under it, a window (the wall below its sill unseen) where it does not.
TEST(DetectDoors, OneDoorPerOpeningAndNoneBesideFurniture) {
  const GridSpec spec{0, 0, 0.05, 100, 60};  // 5 m x 3 m
  LabelGrid rooms(spec, 0);
  Grid<uint8_t> lintel(spec, 0), wall(spec, 0), footprint(spec, 0), floor_seen(spec, 0);
  for (int y = 2; y < 58; ++y) {
    for (int x = 2; x < 98; ++x) {
      footprint.at(x, y) = 1;
      const bool is_wall = x < 4 || x >= 96 || y < 4 || y >= 56 || (x >= 39 && x < 42);
      wall.at(x, y) = is_wall;
      floor_seen.at(x, y) = !is_wall;
      if (!is_wall) rooms.at(x, y) = x < 40 ? 1 : 2;
    }
  }
  for (int y = 20; y < 38; ++y) {  // a 0.9 m door in the middle wall: both faces
    wall.at(39, y) = wall.at(40, y) = wall.at(41, y) = 0;
    lintel.at(39, y) = lintel.at(41, y) = 1;
  }
  const std::vector<DoorInfo> one = DetectDoors(lintel, wall, rooms, footprint, floor_seen, 0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(std::minmax(one[0].room_a, one[0].room_b), std::minmax(1, 2));
  EXPECT_NEAR(one[0].position.x(), 2.0, 0.06);
  EXPECT_NEAR(one[0].position.y(), 1.45, 0.06);
  EXPECT_NEAR(one[0].width, 0.9, 0.06);
  Grid<uint8_t> more = lintel;
  for (int y = 44; y < 54; ++y) more.at(42, y) = 1;  // against the wall: a shelf hides its lower part
  for (int y = 8; y < 18; ++y)
    for (int x = 60; x < 72; ++x) more.at(x, y) = 1;  // a wardrobe's top, 0.6 m deep
  for (int x = 70; x < 88; ++x) more.at(x, 2) = more.at(x, 3) = 1, wall.at(x, 2) = wall.at(x, 3) = 0;     // outer wall
  for (int x = 8; x < 26; ++x) more.at(x, 56) = more.at(x, 57) = 1, wall.at(x, 56) = wall.at(x, 57) = 0;  // window
  // Furniture in front of the window hides the floor there (and the wall
  // below its sill, which is why it reads as a lintel); the floor runs
  // through the door.
  for (int y = 50; y < 56; ++y)
    for (int x = 6; x < 28; ++x) floor_seen.at(x, y) = 0;
  Grid<uint8_t> door_floor = floor_seen;
  for (int x = 70; x < 88; ++x) door_floor.at(x, 2) = door_floor.at(x, 3) = 1;
  const std::vector<DoorInfo> doors = DetectDoors(more, wall, rooms, footprint, door_floor, 0);
  ASSERT_EQ(doors.size(), 2u);
  const DoorInfo& out = doors[0].room_b == 0 ? doors[0] : doors[1];
  EXPECT_EQ(out.room_a, 2);
  EXPECT_EQ(out.room_b, 0);
  EXPECT_NEAR(out.width, 0.9, 0.06);
  // Without the floor test the window is a door to the outside too; with the
  // floor hidden at the outer door as well, neither is one.
  EXPECT_EQ(DetectDoors(more, wall, rooms, footprint, Grid<uint8_t>(), 0).size(), 3u);
  DoorDetectionOptions no_floor_needed;
  no_floor_needed.min_floor_under_outside = 0;
  EXPECT_EQ(DetectDoors(more, wall, rooms, footprint, door_floor, 0, no_floor_needed).size(), 3u);
  Grid<uint8_t> hidden = floor_seen;
  for (int y = 2; y < 8; ++y)
    for (int x = 68; x < 90; ++x) hidden.at(x, y) = 0;
  const std::vector<DoorInfo> inside = DetectDoors(more, wall, rooms, footprint, hidden, 0);
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_NE(inside[0].room_b, 0);
  // 2D maps have no lintel map: no doors.
  EXPECT_TRUE(DetectDoors(Grid<uint8_t>(), wall, rooms, footprint, floor_seen, 0).empty());
}

// Two rooms either side of a wall (rooms of a segmentation: the wall's cells
// belong to neither) in which a 1.5 m stretch is open at every height: one
// open connection there. The door's gap has a lintel above it and is no open
// connection; a gap narrower than open_min_width_m or without floor seen
// across it is none either.
TEST(DetectOpenConnections, WhereRoomsMeetWithNothingBetween) {
  const GridSpec spec{0, 0, 0.05, 100, 80};  // 5 m x 4 m
  LabelGrid rooms(spec, 0);
  Grid<uint8_t> lintel(spec, 0), wall(spec, 0), floor_seen(spec, 0);
  for (int y = 2; y < 78; ++y) {
    for (int x = 2; x < 98; ++x) {
      const bool is_wall = x < 4 || x >= 96 || y < 4 || y >= 76 || (x >= 39 && x < 42);
      wall.at(x, y) = is_wall;
      floor_seen.at(x, y) = !is_wall;
      if (!is_wall) rooms.at(x, y) = x < 40 ? 1 : 2;
    }
  }
  for (int y = 10; y < 28; ++y) {  // a 0.9 m door: open at body height, a lintel above
    wall.at(39, y) = wall.at(40, y) = wall.at(41, y) = 0;
    lintel.at(39, y) = lintel.at(41, y) = 1;
  }
  EXPECT_TRUE(DetectOpenConnections(wall, lintel, rooms, floor_seen, 0).empty()) << "a door is no open connection";
  Grid<uint8_t> open_wall = wall;
  for (int y = 40; y < 70; ++y) {  // 1.5 m with no wall at any height, floor seen through it
    open_wall.at(39, y) = open_wall.at(40, y) = open_wall.at(41, y) = 0;
    floor_seen.at(39, y) = floor_seen.at(40, y) = floor_seen.at(41, y) = 1;
  }
  const std::vector<DoorInfo> open = DetectOpenConnections(open_wall, lintel, rooms, floor_seen, 3);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_TRUE(open[0].open);
  EXPECT_EQ(open[0].floor, 3);
  EXPECT_EQ(std::minmax(open[0].room_a, open[0].room_b), std::minmax(1, 2));
  EXPECT_NEAR(open[0].position.x(), 2.0, 0.06);
  EXPECT_NEAR(open[0].position.y(), 2.75, 0.06);
  // The stretch of wall-free edges, less what lies within the clearance of
  // the wall's ends.
  EXPECT_GT(open[0].width, 1.1);
  EXPECT_LT(open[0].width, 1.55);
  DoorDetectionOptions wide;
  wide.open_min_width_m = 1.8;
  EXPECT_TRUE(DetectOpenConnections(open_wall, lintel, rooms, floor_seen, 0, wide).empty());
  Grid<uint8_t> unseen = floor_seen;
  for (int y = 30; y < 76; ++y)
    for (int x = 30; x < 50; ++x) unseen.at(x, y) = 0;  // nothing seen there: a gap in the scan, not an opening
  EXPECT_TRUE(DetectOpenConnections(open_wall, lintel, rooms, unseen, 0).empty());
  // Plan rooms meet on the wall's centre line (no cells between them).
  LabelGrid touching = rooms;
  for (int y = 4; y < 76; ++y) touching.at(39, y) = 1, touching.at(40, y) = touching.at(41, y) = 2;
  EXPECT_EQ(DetectOpenConnections(open_wall, lintel, touching, floor_seen, 0).size(), 1u);
  EXPECT_TRUE(DetectOpenConnections(wall, lintel, touching, floor_seen, 0).empty());
  EXPECT_TRUE(DetectOpenConnections(Grid<uint8_t>(), lintel, rooms, floor_seen, 0).empty()) << "2D maps: none";
}

TEST(Segment, HollowsOfThickWallsAreNotRooms) {
  // Two 4 x 4 m rooms either side of a 0.8 m wall scanned on its two faces
  // only: between them a 0.8 x 4 m strip without a point, which the footprint
  // fills (a hole under 4 m²) and which is as large as a closet.
  PointCloud cloud;
  Rng rng(7);
  const float step = 0.03f;
  auto add = [&](float x, float y, float z) {
    cloud.positions.emplace_back(x + rng.Uniform(-0.003, 0.003), y + rng.Uniform(-0.003, 0.003),
                                 z + rng.Uniform(-0.003, 0.003));
  };
  for (float x0 : {0.0f, 4.8f}) {
    for (float x = x0; x <= x0 + 4.0f; x += step)
      for (float y = 0; y <= 4.0f; y += step) {
        add(x, y, 0.0f);  // floor
        add(x, y, 2.6f);  // ceiling
      }
    for (float z = 0; z <= 2.6f; z += step) {
      for (float y = 0; y <= 4.0f; y += step) {
        add(x0, y, z);
        add(x0 + 4.0f, y, z);
      }
      for (float x = x0; x <= x0 + 4.0f; x += step) {
        add(x, 0.0f, z);
        add(x, 4.0f, z);
      }
    }
  }
  for (float z = 0; z <= 2.6f; z += step) {  // the exterior wall closes the hollow's ends
    for (float x = 4.0f; x <= 4.8f; x += step) {
      add(x, 0.0f, z);
      add(x, 4.0f, z);
    }
  }
  // The geometric detector's rule (the fused one's rooms also grow into what
  // the network reads as inside a room).
  SegmentOptions geometric;
  geometric.detector_kind = DetectorKind::kGeometric;
  const Segmentation seg = SegmentPointCloud(cloud, geometric);
  SegmentOptions keep = geometric;
  keep.detector.min_floor_seen_share = 0;
  const Segmentation kept = SegmentPointCloud(cloud, keep);
  EXPECT_EQ(seg.layout.rooms.size(), 2u);
  EXPECT_EQ(kept.layout.rooms.size(), 3u) << "the hollow is a region of its own when kept";
  // Each room takes its half of the wall (rooms reach wall centre lines).
  for (const RoomInfo& r : seg.layout.rooms) EXPECT_NEAR(SignedArea(r.polygon), 16.0 + 0.4 * 4.0, 1.5);
}

TEST(Segment, OutputFilesAndLabelImageAgreeWithRoomsJson) {
  const fs::path dir = Scratch();
  const synth::SynthResult b = Building(24, 1, 5, 200000);
  const Segmentation seg = SegmentPointCloud(b.cloud, SegmentOptions{});
  WriteSegmentation(dir, seg);
  const BuildingLayout back = ReadLayout(dir / "rooms.json");
  ASSERT_EQ(back.rooms.size(), seg.layout.rooms.size());
  ASSERT_TRUE(back.floors[0].grid);
  for (const char* f : {"_rooms.png", "_density.png", "_border.png", "_combined.png", "_overlay.png"}) {
    EXPECT_TRUE(fs::exists(dir / ("floor0" + std::string(f)))) << f;
  }
  const FloorGrid& g = *back.floors[0].grid;
  const LabelGrid labels =
      ImageToLabels(ReadPngGray16(dir / g.label_image), GridSpec{g.origin_x, g.origin_y, g.cell_m, g.width, g.height});
  EXPECT_EQ(labels.data, seg.floors[0].rooms.data);
}

// A drawn map: a 12 x 6 m box split into three rooms by two walls, each
// with a 0.9 m door, plus a free-standing table in the middle room.
Image8 ThreeRoomMap() {
  const int w = 260, h = 140;  // 0.05 m per pixel, 0.5 m margin
  Image8 img(w, h, 1, 205);    // unknown outside
  auto fill = [&](int x0, int y0, int x1, int y1, uint8_t v) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) img.at(x, y) = v;
  };
  fill(10, 10, 250, 130, 0);     // walls
  fill(13, 13, 247, 127, 254);   // free inside
  fill(90, 13, 93, 127, 0);      // wall at x = 4 m
  fill(170, 13, 173, 127, 0);    // wall at x = 8 m
  fill(90, 60, 93, 78, 254);     // 0.9 m door
  fill(170, 90, 173, 108, 254);  // 0.9 m door
  fill(120, 60, 140, 75, 0);     // a table
  return img;
}

TEST(Segment, OccupancyMapRoomsAreAlignedWithTheMap) {
  const fs::path dir = Scratch();
  WritePng(dir / "map.png", ThreeRoomMap());
  std::ofstream(dir / "map.yaml") << "image: map.png\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: "
                                     "0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const OccupancyMap map = ReadOccupancyMap(dir / "map.yaml");
  EXPECT_DOUBLE_EQ(map.origin_x, -1.0);
  EXPECT_DOUBLE_EQ(map.origin_y, 2.0);
  const Segmentation seg = SegmentOccupancyMap(map, SegmentOptions{});
  ASSERT_EQ(seg.layout.rooms.size(), 3u);
  const LabelGrid& labels = seg.floors[0].rooms;
  EXPECT_EQ(labels.width(), 260);
  EXPECT_EQ(labels.height(), 140);
  // Pixel (50, 40) of the image is in the first room, (210, 40) in the last;
  // the table pixel belongs to the middle room (clutter, not a wall).
  const Image16 image = LabelsToImage(labels);
  EXPECT_NE(image.at(50, 40), 0);
  EXPECT_NE(image.at(210, 40), 0);
  EXPECT_NE(image.at(50, 40), image.at(210, 40));
  EXPECT_EQ(image.at(130, 65), image.at(130, 30));
  EXPECT_EQ(image.at(11, 11), 0);  // walls are not room in a 2D map
  // World coordinates: the first room's polygon lies in x [-1 + 0.65, -1 + 4.5].
  const Box2 box = Bounds(seg.layout.rooms.front().polygon);
  EXPECT_GT(box.min.x(), -1.0 + 0.6);
  EXPECT_LT(box.max.x(), -1.0 + 4.7);
}

// Free-space grid (1 = free) from rows of text, row 0 at the top: '.' free, '#' obstacle.
Grid<uint8_t> GridFromText(const std::vector<std::string>& rows) {
  const int h = static_cast<int>(rows.size()), w = static_cast<int>(rows[0].size());
  Grid<uint8_t> g(GridSpec{0, 0, 0.05, w, h}, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) g.at(x, h - 1 - y) = rows[y][x] == '.';
  return g;
}

TEST(CloseWallGaps, ClosesGapsInWallLinesOnly) {
  // A corridor (rows 1-4) under a thin wall line (row 5) with two openings:
  // from a stub to the tip of a partition, and from that tip to a stub. Row 10
  // holds a free-standing wall whose right end faces the outer wall's side,
  // and a partition (rows 11-12) whose tip faces a free run that no stub ends:
  // neither is closed, nor any cross-section of the corridor.
  const std::vector<std::string> rows = {
      "##################################",  // 0
      "#................................#",  // 1
      "#................................#",  // 2
      "#................................#",  // 3
      "#................................#",  // 4
      "#####........##.......############",  // 5: stub, gap of 8, partition tip, gap of 7, stub
      "#............##..................#",  // 6
      "#............##..................#",  // 7
      "#............##..................#",  // 8
      "#............##..................#",  // 9
      "#.......................######...#",  // 10: a wall 3 cells before the outer wall's side
      "#.....................#..........#",  // 11: a partition's tip
      "#.....................#..........#",  // 12
      "##################################",  // 13
  };
  const Grid<uint8_t> free = GridFromText(rows);
  const Grid<uint8_t> closed = CloseWallGaps(
      free, WallGapCells{/*max_gap=*/10, /*min_stub=*/3, /*max_thickness=*/3, /*min_side=*/2, /*open_radius=*/0});
  auto at = [&](const Grid<uint8_t>& g, int x, int row) { return g.at(x, free.height() - 1 - row); };
  for (int x = 5; x <= 12; ++x) EXPECT_EQ(at(closed, x, 5), 0) << "stub to tip, x " << x;
  for (int x = 15; x <= 21; ++x) EXPECT_EQ(at(closed, x, 5), 0) << "tip to stub, x " << x;
  // Nothing else changes.
  int changed = 0;
  for (size_t c = 0; c < free.size(); ++c) changed += free.data[c] != closed.data[c];
  EXPECT_EQ(changed, 8 + 7);
  // A junction: the same stub facing the side of a long wall 4 cells away.
  const std::vector<std::string> junction = {
      "##############", "#.......#....#", "#.......#....#", "#.####..#....#",
      "#.......#....#", "#.......#....#", "##############",
  };
  const Grid<uint8_t> j = GridFromText(junction);
  EXPECT_EQ(CloseWallGaps(j, WallGapCells{10, 3, 3, 2, 0}).data, j.data);
  // The same stub facing the tip of a partition is closed.
  const std::vector<std::string> tip = {
      "##############", "#.......#....#", "#.......#....#", "#.####..#....#",
      "#............#", "#............#", "##############",
  };
  const Grid<uint8_t> t = GridFromText(tip);
  const Grid<uint8_t> tc = CloseWallGaps(t, WallGapCells{10, 3, 3, 2, 0});
  EXPECT_EQ(tc.at(6, 3), 0);
  EXPECT_EQ(tc.at(7, 3), 0);
  EXPECT_EQ(CloseWallGaps(t, WallGapCells{1, 3, 3, 2, 0}).data, t.data);  // wider than the largest gap
}

TEST(CloseWallGaps, WallsDrawnAsTwoStrokesAreWalls) {
  // A wall drawn as two strokes with a white line between them (rows 13-15),
  // with a 10-cell gap, between a room (rows 1-12) and a corridor (16-28).
  Grid<uint8_t> free(GridSpec{0, 0, 0.05, 40, 30}, 0);
  for (int y = 1; y < 29; ++y)
    for (int x = 1; x < 39; ++x) free.at(x, y) = 1;
  for (int x = 1; x < 39; ++x) {
    if (x >= 16 && x <= 25) continue;
    free.at(x, 13) = free.at(x, 15) = 0;
  }
  const WallGapCells opened{12, 3, 4, 3, 1};
  const Grid<uint8_t> closed = CloseWallGaps(free, opened);
  for (int y = 13; y <= 15; ++y)
    for (int x = 16; x <= 25; ++x) EXPECT_EQ(closed.at(x, y), 0) << x << ", " << y;
  EXPECT_EQ(closed.at(15, 14), 0);  // the white line's end is closed too: no leak beside the gap
  EXPECT_EQ(closed.at(10, 14), 1);  // the rest of the line stays as given
  EXPECT_EQ(closed.at(20, 8), 1);
  EXPECT_EQ(closed.at(20, 22), 1);
  // Read as given, each stroke has only a one-cell line of space beside it: no wall, nothing closed.
  EXPECT_EQ(CloseWallGaps(free, WallGapCells{12, 3, 4, 3, 0}).data, free.data);
}

// Three 2.5 m cubicles, open onto a 1.2 m corridor through 1.5-2 m gaps in
// their front wall: the corridor is as wide as its widest point, so no neck
// separates it from the cubicles; the gaps in the wall line do.
Image8 CubicleMap() {
  const int w = 164, h = 84;
  Image8 img(w, h, 1, 0);
  auto fill = [&](int x0, int y0, int x1, int y1, uint8_t v) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) img.at(x, y) = v;
  };
  fill(2, 2, 160, 26, 254);  // corridor, 24 px
  for (int k = 0; k < 3; ++k) {
    const int x0 = 2 + 54 * k;
    fill(x0, 28, x0 + 52, 78, 254);                       // cubicle, 2 px walls between
    fill(x0 + 10, 26, x0 + (k == 2 ? 40 : 52), 28, 254);  // opening (the last between two stubs)
  }
  return img;
}

TEST(Segment, CubiclesOpenOntoANarrowCorridorAreRooms) {
  OccupancyMap map;
  map.image = CubicleMap();
  SegmentOptions options;
  const Segmentation seg = SegmentOccupancyMap(map, options);
  const Image16 labels = LabelsToImage(seg.floors[0].rooms);
  EXPECT_EQ(seg.layout.rooms.size(), 4u);
  const uint16_t corridor = labels.at(80, 14);
  EXPECT_NE(corridor, 0);
  EXPECT_EQ(labels.at(5, 14), corridor);
  EXPECT_EQ(labels.at(155, 14), corridor);
  std::set<uint16_t> cubicles;
  for (int k = 0; k < 3; ++k) {
    const int x0 = 2 + 54 * k;
    const uint16_t id = labels.at(x0 + 26, 60);
    EXPECT_NE(id, 0);
    EXPECT_NE(id, corridor);
    cubicles.insert(id);
    // The corridor in front of the cubicle and the closed opening.
    EXPECT_EQ(labels.at(x0 + 26, 20), corridor) << "cubicle " << k;
    EXPECT_NE(labels.at(x0 + 26, 27), 0) << "the opening's cells belong to a room";
  }
  EXPECT_EQ(cubicles.size(), 3u);
  // Without the wall-gap rule the corridor's cells in front of the cubicles go to them.
  options.map_wall_gap_m = 0;
  const Image16 open = LabelsToImage(SegmentOccupancyMap(map, options).floors[0].rooms);
  int corridor_cells_lost = 0;
  for (int k = 0; k < 3; ++k) corridor_cells_lost += open.at(2 + 54 * k + 26, 20) != open.at(80, 14);
  EXPECT_GT(corridor_cells_lost, 0);
}

TEST(Segment, BadInputGivesErrorsOrEmptyResultsNotCrashes) {
  const fs::path dir = Scratch();
  EXPECT_THROW(SegmentPointCloud(PointCloud{}, SegmentOptions{}), Error);
  SegmentOptions bad;
  bad.maps.cell_m = 0;
  PointCloud some;
  some.positions = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_THROW(SegmentPointCloud(some, bad), Error);
  bad.maps.cell_m = -1;
  EXPECT_THROW(SegmentPointCloud(some, bad), Error);
  // A 2 km cloud at 5 cm is 40,000 cells per side: refused before allocating.
  PointCloud huge;
  huge.positions = {{0, 0, 0}, {2000, 1, 0}, {0, 0, 2.5}, {2000, 1, 2.5}};
  EXPECT_THROW(SegmentPointCloud(huge, SegmentOptions{}), Error);
  // One wall: a vertical plane of points. A valid result, no room.
  PointCloud wall;
  for (int i = 0; i < 4000; ++i) wall.positions.emplace_back(0.001f * (i % 100) * 50, 0.0f, 0.001f * (i / 100) * 60);
  const Segmentation w = SegmentPointCloud(wall, SegmentOptions{});
  EXPECT_TRUE(w.layout.rooms.empty());
  EXPECT_FALSE(w.notes.empty());
  // All points on one plane (a floor and nothing else).
  PointCloud plane;
  Rng rng(1);
  for (int i = 0; i < 20000; ++i) plane.positions.emplace_back(rng.Uniform(0, 8), rng.Uniform(0, 5), 0.0f);
  const Segmentation p = SegmentPointCloud(plane, SegmentOptions{});
  EXPECT_LE(p.layout.rooms.size(), 1u);
  EXPECT_FALSE(p.notes.empty());
  // A 2D map with no free space.
  OccupancyMap full;
  full.image = Image8(50, 40, 1, 0);
  const Segmentation f = SegmentOccupancyMap(full, SegmentOptions{});
  EXPECT_TRUE(f.layout.rooms.empty());
  EXPECT_FALSE(f.notes.empty());
  // A YAML whose image is missing, and one without a resolution.
  std::ofstream(dir / "a.yaml") << "image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  EXPECT_THROW(ReadOccupancyMap(dir / "a.yaml"), FileError);
  std::ofstream(dir / "b.yaml") << "image: x.png\norigin: [0, 0, 0]\n";
  EXPECT_THROW(ReadOccupancyMap(dir / "b.yaml"), FileError);
  WritePng(dir / "m.png", ThreeRoomMap());
  EXPECT_THROW(ReadOccupancyMap(dir / "m.png"), FileError);  // no resolution given
  EXPECT_THROW(ReadOccupancyMap(dir / "m.png", 0.0), FileError);
}

TEST(Segment, PgmMapsReadLikePng) {
  const fs::path dir = Scratch();
  const Image8 img = ThreeRoomMap();
  std::ofstream out(dir / "m.pgm", std::ios::binary);
  out << "P5\n# made by a test\n" << img.width << " " << img.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(img.pixels.data()), static_cast<std::streamsize>(img.pixels.size()));
  out.close();
  EXPECT_EQ(ReadPgm(dir / "m.pgm").pixels, img.pixels);
  EXPECT_EQ(SegmentOccupancyMap(ReadOccupancyMap(dir / "m.pgm", 0.05), SegmentOptions{}).layout.rooms.size(), 3u);
}

}  // namespace
}  // namespace openplace
