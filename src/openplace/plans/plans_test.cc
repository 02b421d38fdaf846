#include "openplace/plans/import.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "openplace/geometry/polygon.h"
#include "openplace/io/png.h"
#include "openplace/segment/polygonize.h"
#include "openplace/synth/synth.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

// Rooms of one floor must not overlap: rasterised, no cell belongs to two.
void ExpectSimpleAndDisjoint(const BuildingLayout& layout, double cell_m = 0.05) {
  Box2 box{{1e300, 1e300}, {-1e300, -1e300}};
  for (const auto& r : layout.rooms) {
    EXPECT_TRUE(IsSimple(r.polygon)) << "room " << r.id;
    EXPECT_GT(SignedArea(r.polygon), 0) << "room " << r.id;
    for (const auto& v : r.polygon) box.min = box.min.cwiseMin(v), box.max = box.max.cwiseMax(v);
  }
  GridSpec spec{box.min.x() - 0.1, box.min.y() - 0.1, cell_m, int((box.Width() + 0.2) / cell_m) + 1,
                int((box.Height() + 0.2) / cell_m) + 1};
  LabelGrid count(spec, 0);
  for (const auto& r : layout.rooms) {
    LabelGrid one(spec, 0);
    RasterizePolygon(r.polygon, 1, one);
    for (size_t c = 0; c < one.size(); ++c) count.data[c] += one.data[c];
  }
  size_t overlapping = 0;
  for (const int32_t v : count.data) overlapping += v > 1;
  EXPECT_EQ(overlapping, 0u);
}

// A plan on `spec` with no regions and every cell's wall flag set to `wall`.
RasterPlan BlankPlan(const GridSpec& spec, uint8_t wall) {
  RasterPlan plan;
  plan.spec = spec;
  plan.regions = LabelGrid(spec, 0);
  plan.wall = Grid<uint8_t>(spec, wall);
  return plan;
}

TEST(RasterPlan, RoomsGrowIntoTheWallBetweenThemAndKeepTheirTypes) {
  GridSpec spec{0, 0, 0.1, 60, 30};
  RasterPlan plan = BlankPlan(spec, 0);
  // Outer wall ring 2 cells thick around x in [5, 55), y in [5, 25); inner wall at x 29-30.
  for (int y = 5; y < 25; ++y) {
    for (int x = 5; x < 55; ++x) {
      const bool ring = x < 7 || x >= 53 || y < 7 || y >= 23;
      const bool inner = x == 29 || x == 30;
      if (ring || inner)
        plan.wall.at(x, y) = 1;
      else
        plan.regions.at(x, y) = x < 29 ? 1 : 2;
    }
  }
  plan.regions.at(40, 15) = 3;  // a one-cell speck: dropped
  plan.types[1] = {"kitchen"};
  plan.types[2] = {"living room", "dining room"};
  RasterPlanOptions options;
  options.wall_growth_m = 0.3;
  const RasterPlanResult r = LayoutFromRaster(plan, options);
  ASSERT_EQ(r.layout.rooms.size(), 2u);
  EXPECT_EQ(r.dropped_small, 1);
  ExpectSimpleAndDisjoint(r.layout, 0.1);
  const RoomInfo& a = r.layout.rooms[0];
  const RoomInfo& b = r.layout.rooms[1];
  EXPECT_EQ(a.type, "kitchen");
  EXPECT_EQ(b.types, (std::vector<std::string>{"living room", "dining room"}));
  // They meet at the inner wall's centre line, x = 3.0 m.
  EXPECT_NEAR(Bounds(a.polygon).max.x(), 3.0, 1e-9);
  EXPECT_NEAR(Bounds(b.polygon).min.x(), 3.0, 1e-9);
  // And half the outer wall (cells 5 and 6): the outside takes the outer half.
  EXPECT_NEAR(Bounds(a.polygon).min.x(), 0.6, 1e-9);
}

// Rooms whose only boundary is a change of class (CubiCasa's open kitchen):
// with open_boundaries, one open connection along the wall-free stretch of
// their boundary and none along the walled part; without, none.
TEST(RasterPlan, RoomsMeetingWithoutAWallAreOpenlyConnected) {
  GridSpec spec{0, 0, 0.1, 60, 30};
  RasterPlan plan = BlankPlan(spec, 0);
  for (int y = 5; y < 25; ++y) {
    for (int x = 5; x < 55; ++x) {
      const bool ring = x < 7 || x >= 53 || y < 7 || y >= 23;
      const bool inner = (x == 29 || x == 30) && y < 12;  // walled below y = 1.2 m, open above (1.1 m)
      if (ring || inner)
        plan.wall.at(x, y) = 1;
      else
        plan.regions.at(x, y) = x < 30 ? 1 : 2;
    }
  }
  plan.types[1] = {"kitchen"};
  plan.types[2] = {"living room"};
  RasterPlanOptions options;
  options.wall_growth_m = 0.3;
  EXPECT_TRUE(LayoutFromRaster(plan, options).layout.doors.empty());
  options.open_boundaries = true;
  const RasterPlanResult r = LayoutFromRaster(plan, options);
  ASSERT_EQ(r.layout.rooms.size(), 2u);
  ExpectSimpleAndDisjoint(r.layout, 0.1);
  ASSERT_EQ(r.layout.doors.size(), 1u);
  EXPECT_EQ(r.open_boundaries, 1);
  const DoorInfo& d = r.layout.doors[0];
  EXPECT_TRUE(d.open);
  EXPECT_EQ(std::minmax(d.room_a, d.room_b), std::minmax(r.layout.rooms[0].id, r.layout.rooms[1].id));
  EXPECT_NEAR(d.width, 1.1, 1e-9);  // rows 12-22
  EXPECT_NEAR(d.position.x(), 3.0, 1e-9);
  EXPECT_NEAR(d.position.y(), 1.75, 1e-9);
  options.min_open_boundary_m = 1.2;  // shorter than that: no connection
  EXPECT_TRUE(LayoutFromRaster(plan, options).layout.doors.empty());
}

TEST(RasterPlan, ARingAroundRoomsIsSplitNotMerged) {
  // A 1 m wide corridor ring around a block of two 3 m x 6 m offices (0.1 m cells).
  GridSpec spec{0, 0, 0.1, 120, 100};
  RasterPlan plan = BlankPlan(spec, 1);
  for (int y = 10; y < 90; ++y) {
    for (int x = 10; x < 110; ++x) {
      const bool ring = x < 20 || x >= 100 || y < 20 || y >= 80;
      const bool office_wall = !ring && (x == 20 || x == 99 || y == 20 || y == 79 || x == 60);
      if (ring)
        plan.regions.at(x, y) = 1, plan.wall.at(x, y) = 0;
      else if (!office_wall)
        plan.regions.at(x, y) = x < 60 ? 2 : 3, plan.wall.at(x, y) = 0;
    }
  }
  plan.types = {{1, {"corridor"}}, {2, {"office"}}, {3, {"office"}}};
  RasterPlanOptions options;
  options.wall_growth_m = 0.1;
  const RasterPlanResult r = LayoutFromRaster(plan, options);
  EXPECT_EQ(r.merged_enclosed, 0);
  EXPECT_EQ(r.split_around, 1);
  int offices = 0, corridors = 0;
  for (const RoomInfo& room : r.layout.rooms) {
    offices += room.type == "office";
    corridors += room.type == "corridor";
    EXPECT_TRUE(IsSimple(room.polygon)) << room.id;
    EXPECT_GT(SignedArea(room.polygon), 0) << room.id;
  }
  EXPECT_EQ(offices, 2);
  EXPECT_EQ(corridors, 2);
  // The corridor pieces are joined by open connections (no wall in synth), and the pieces plus the
  // offices cover what the ring and the offices covered, without overlapping.
  int opens = 0;
  for (const DoorInfo& d : r.layout.doors) opens += d.open;
  EXPECT_EQ(opens, 2);  // the ring cut on one line: two U-shaped pieces that meet twice
  double total = 0;
  for (const RoomInfo& room : r.layout.rooms) total += Area(room.polygon);
  LabelGrid raster(spec, 0);
  size_t overlap = 0;
  for (const RoomInfo& room : r.layout.rooms) {
    LabelGrid one(spec, 0);
    RasterizePolygon(room.polygon, 1, one);
    for (size_t c = 0; c < one.size(); ++c) {
      if (one.data[c] && raster.data[c]) ++overlap;
      if (one.data[c]) raster.data[c] = 1;
    }
  }
  EXPECT_EQ(overlap, 0u);
  EXPECT_NEAR(total, 102 * 82 * 0.01, 0.5);  // the building and the one-cell exterior wall they grow into
}

TEST(RasterPlan, EnclosedRoomsMergeAndPinchesAreCut) {
  GridSpec spec{0, 0, 0.1, 40, 40};
  RasterPlan plan = BlankPlan(spec, 1);
  for (int y = 5; y < 35; ++y) {
    for (int x = 5; x < 35; ++x) plan.regions.at(x, y) = 1, plan.wall.at(x, y) = 0;
  }
  // A walled-in closet in the middle of room 1.
  for (int y = 15; y < 25; ++y) {
    for (int x = 15; x < 25; ++x) {
      const bool edge = x == 15 || x == 24 || y == 15 || y == 24;
      plan.regions.at(x, y) = edge ? 0 : 2;
      plan.wall.at(x, y) = edge ? 1 : 0;
    }
  }
  plan.types[2] = {"closet"};
  RasterPlanOptions options;
  options.min_room_area_m2 = 0.2;
  options.wall_growth_m = 0.1;
  const RasterPlanResult r = LayoutFromRaster(plan, options);
  ASSERT_EQ(r.layout.rooms.size(), 1u);
  EXPECT_EQ(r.merged_enclosed, 1);
  EXPECT_EQ(r.layout.rooms[0].type, "closet");
  // Two squares touching at a corner: the traced outline stays simple.
  RasterPlan pinch = BlankPlan(spec, 0);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      if ((x >= 5 && x < 20 && y >= 5 && y < 20) || (x >= 20 && x < 35 && y >= 20 && y < 35))
        pinch.regions.at(x, y) = 1;
    }
  }
  const RasterPlanResult p = LayoutFromRaster(pinch, options);
  ExpectSimpleAndDisjoint(p.layout, 0.1);
}

// A two-room R2V plan: 400 x 200 px, a wall at x = 200 with a 40 px door.
std::string TinyR2V() {
  return "0\t0\t400\t0\twall\t1\t1\n400\t0\t400\t200\twall\t1\t1\n400\t200\t0\t200\twall\t1\t1\n"
         "0\t200\t0\t0\twall\t1\t1\n200\t0\t200\t200\twall\t1\t1\n"
         "200\t80\t200\t120\tdoor\t1\t1\n0\t60\t0\t100\tdoor\t1\t1\n"
         "80\t90\t120\t110\tkitchen\t1\t1\n280\t20\t320\t40\tbedroom\t1\t1\n"
         "20\t150\t60\t190\tcooking_counter\t1\t4\n";
}

TEST(ImportR2V, RoomsDoorsFixturesAndScale) {
  const fs::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "plan.txt", TinyR2V());
  const ImportedPlan plan = ImportR2V(dir / "plan.txt");
  // The lower-quartile door, 40 px, is 0.8 m (no bathtub or toilet to vote): 0.02 m per pixel, 8 x 4 m.
  EXPECT_NEAR(plan.layout.metadata["scale_m_per_px"].get<double>(), 0.8 / 40, 1e-9);
  ASSERT_EQ(plan.layout.rooms.size(), 2u);
  ExpectSimpleAndDisjoint(plan.layout);
  const RoomInfo* kitchen = nullptr;
  const RoomInfo* bedroom = nullptr;
  for (const auto& r : plan.layout.rooms) (r.type == "kitchen" ? kitchen : bedroom) = &r;
  ASSERT_TRUE(kitchen && bedroom && bedroom->type == "bedroom");
  EXPECT_NEAR(Area(kitchen->polygon), 4.0 * 4.0, 0.4);
  // Image y grows down, layout y up: the kitchen label (x 80-120 px) is on the left.
  EXPECT_LT(Centroid(kitchen->polygon).x(), Centroid(bedroom->polygon).x());
  // An inner door between the rooms and an exterior door.
  ASSERT_EQ(plan.layout.doors.size(), 2u);
  int inner = 0, exterior = 0;
  for (const auto& d : plan.layout.doors) {
    (d.room_b == 0 ? exterior : inner) += 1;
    EXPECT_NEAR(d.width, 0.8, 1e-6);
  }
  EXPECT_EQ(inner, 1);
  EXPECT_EQ(exterior, 1);
  // The cooking counter, in the kitchen, near the bottom-left (high image y = low layout y).
  ASSERT_EQ(plan.layout.objects.size(), 1u);
  EXPECT_EQ(plan.layout.objects[0].category, "counter");
  EXPECT_EQ(plan.layout.objects[0].room, kitchen->id);
  EXPECT_LT(plan.layout.objects[0].center.y(), 1.5);
  // synth --layout builds a scan from it, furnishing the bedroom that has no fixture.
  synth::SynthOptions o;
  o.sampling.target_points = 50000;
  const synth::SynthResult scene = synth::Synthesize(o, &plan.layout);
  EXPECT_EQ(scene.cloud.size(), 50000u);
  int in_bedroom = 0;
  for (const auto& obj : scene.truth.objects) in_bedroom += obj.room == bedroom->id;
  EXPECT_GT(in_bedroom, 0);
}

TEST(ImportR2V, BadFilesNameTheProblem) {
  const fs::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "bad.txt", "0\t0\t400\t0\twall\t1\t1\nnot a line\n");
  testing_util::ExpectFileError([&] { ImportR2V(dir / "bad.txt"); }, "bad.txt:2");
  testing_util::WriteBytes(dir / "few.txt", "0\t0\t400\t0\twall\t1\t1\n");
  testing_util::ExpectFileError([&] { ImportR2V(dir / "few.txt"); }, "fewer than 3 wall");
  testing_util::ExpectFileError([&] { ImportR2V(dir / "none.txt"); }, "none.txt");
}

// A CubiCasa class raster of 300 x 160 px, walls 6 px thick (0.025 m per
// pixel by the wall estimate): kitchen left, bedroom right, each 131 x 128 px.
Image8 KitchenAndBedroomRaster() {
  Image8 image(300, 160, 1, 0);
  for (int y = 10; y < 150; ++y) {
    for (int x = 10; x < 290; ++x) {
      const bool wall = x < 16 || x >= 284 || y < 16 || y >= 144 || (x >= 147 && x < 153);
      image.at(x, y) = wall ? 2 : (x < 150 ? 3 : 5);
    }
  }
  return image;
}

TEST(ImportCubiCasa, ClassesBecomeTypedRoomsAtTheRoomSizeScale) {
  // The median bedroom of 10.5 m2 gives sqrt(10.5 / 16768) m per pixel.
  Image8 image = KitchenAndBedroomRaster();
  const fs::path dir = testing_util::ScratchDir();
  WritePng(dir / "7.png", image);
  const ImportedPlan plan = ImportCubiCasa(dir / "7.png");
  EXPECT_NEAR(plan.layout.metadata["scale_m_per_px"].get<double>(), std::sqrt(10.5 / 16768.0), 1e-9);
  EXPECT_NEAR(plan.layout.metadata["scale_from_walls_m_per_px"].get<double>(), 0.15 / 6, 1e-9);
  ASSERT_EQ(plan.layout.rooms.size(), 2u);
  ExpectSimpleAndDisjoint(plan.layout);
  std::vector<std::string> types;
  for (const auto& r : plan.layout.rooms) types.push_back(r.type);
  std::sort(types.begin(), types.end());
  EXPECT_EQ(types, (std::vector<std::string>{"bedroom", "kitchen"}));
  // Without a bedroom, the median room (7 m2); without rooms the wall estimate would stand.
  for (int y = 16; y < 144; ++y) {
    for (int x = 153; x < 284; ++x) image.at(x, y) = 6;
  }
  WritePng(dir / "8.png", image);
  EXPECT_NEAR(ImportCubiCasa(dir / "8.png").layout.metadata["scale_m_per_px"].get<double>(), std::sqrt(7.0 / 16768.0),
              1e-9);
  Image8 rgb(4, 4, 3, 0);
  WritePng(dir / "rgb.png", rgb);
  testing_util::ExpectFileError([&] { ImportCubiCasa(dir / "rgb.png"); }, "palette");
}

// The plan of KitchenAndBedroomRaster drawn as
// img_partition draws it: fitted to 512 x 512 and centred, walls red, door
// rectangles blue, window rectangles black. `shift_px` moves the drawing off
// the raster (right and down).
Image8 PartitionDrawing(const Image8& classes, int shift_px) {
  const PartitionFrame f = FitPartitionFrame(classes.width, classes.height, 512, 512);
  Image8 d(512, 512, 3, 255);
  const auto paint = [&](int x0, int y0, int x1, int y1, Rgb8 c, bool outline) {
    const int dx0 = int(f.offset_x + f.scale * x0) + shift_px, dx1 = int(f.offset_x + f.scale * x1) + shift_px;
    const int dy0 = int(f.offset_y + f.scale * y0) + shift_px, dy1 = int(f.offset_y + f.scale * y1) + shift_px;
    for (int y = std::max(0, dy0); y < std::min(512, dy1); ++y) {
      for (int x = dx0; x < dx1; ++x) {
        if (x < 0 || x >= 512 || (outline && x > dx0 && x < dx1 - 1 && y > dy0 && y < dy1 - 1)) continue;
        d.at(x, y, 0) = c.r, d.at(x, y, 1) = c.g, d.at(x, y, 2) = c.b;
      }
    }
  };
  for (int y = 0; y < classes.height; ++y)
    for (int x = 0; x < classes.width; ++x)
      if (classes.at(x, y) == 2) paint(x, y, x + 1, y + 1, Rgb8{255, 0, 0}, false);
  paint(147, 60, 153, 90, Rgb8{0, 0, 255}, true);  // kitchen - bedroom, 30 px
  paint(50, 10, 80, 16, Rgb8{0, 0, 255}, true);    // kitchen - outside, in the top wall
  paint(60, 80, 90, 86, Rgb8{0, 0, 255}, true);    // inside the kitchen: no door
  paint(190, 144, 250, 150, Rgb8{0, 0, 0}, true);  // the bedroom's window, in the bottom wall
  paint(284, 10, 286, 12, Rgb8{0, 0, 0}, false);   // a junction dot: not a window
  return d;
}

TEST(ImportCubiCasa, DoorsAndWindowsFromTheDrawingBesideTheRaster) {
  const Image8 classes = KitchenAndBedroomRaster();
  const fs::path dir = testing_util::ScratchDir();
  fs::create_directories(dir / "annotation");
  fs::create_directories(dir / "img_partition");
  WritePng(dir / "annotation" / "7.png", classes);
  WritePng(dir / "img_partition" / "7.png", PartitionDrawing(classes, 0));
  ImportOptions options;
  options.partition_openings = true;
  const ImportedPlan plan = ImportCubiCasa(dir / "annotation" / "7.png", options);
  const double m = plan.layout.metadata["scale_m_per_px"].get<double>();
  EXPECT_EQ(plan.layout.metadata["openings"], "img_partition");
  EXPECT_GT(plan.layout.metadata["partition_wall_agreement"].get<double>(), 0.95);
  EXPECT_EQ(plan.layout.metadata["unmatched_doors"], 1);  // the mark inside the kitchen
  std::map<std::string, int> id;
  for (const auto& r : plan.layout.rooms) id[r.type] = r.id;
  ASSERT_EQ(plan.layout.doors.size(), 2u);
  const DoorInfo& inner = plan.layout.doors[0].room_b ? plan.layout.doors[0] : plan.layout.doors[1];
  const DoorInfo& outer = plan.layout.doors[0].room_b ? plan.layout.doors[1] : plan.layout.doors[0];
  EXPECT_EQ(std::minmax(inner.room_a, inner.room_b), std::minmax(id["kitchen"], id["bedroom"]));
  EXPECT_NEAR(inner.position.x(), 150 * m, 0.05);
  EXPECT_NEAR(inner.position.y(), (160 - 75) * m, 0.05);
  EXPECT_NEAR(inner.width, 30 * m, 0.05);
  EXPECT_FALSE(inner.open);
  EXPECT_EQ(outer.room_a, id["kitchen"]);
  EXPECT_EQ(outer.room_b, 0);
  EXPECT_NEAR(outer.position.x(), 65 * m, 0.05);
  ASSERT_EQ(plan.layout.windows.size(), 1u);
  EXPECT_EQ(plan.layout.windows[0].room, id["bedroom"]);
  EXPECT_NEAR(plan.layout.windows[0].width, 60 * m, 0.05);
  EXPECT_NEAR(plan.layout.windows[0].position.y(), (160 - 147) * m, 0.05);
  // Off by default; a drawing that does not fit its raster is not used, and says so.
  EXPECT_TRUE(ImportCubiCasa(dir / "annotation" / "7.png").layout.doors.empty());
  WritePng(dir / "img_partition" / "7.png", PartitionDrawing(classes, 40));
  const ImportedPlan shifted = ImportCubiCasa(dir / "annotation" / "7.png", options);
  EXPECT_LT(shifted.layout.metadata["partition_wall_agreement"].get<double>(), 0.5);
  EXPECT_EQ(shifted.layout.metadata["openings"], "none");
  EXPECT_TRUE(shifted.layout.doors.empty());
  ASSERT_EQ(shifted.notes.size(), 1u);
  EXPECT_NE(shifted.notes[0].find("not used"), std::string::npos) << shifted.notes[0];
  fs::remove(dir / "img_partition" / "7.png");
  const ImportedPlan alone = ImportCubiCasa(dir / "annotation" / "7.png", options);
  EXPECT_TRUE(alone.layout.doors.empty());
  ASSERT_EQ(alone.notes.size(), 1u);
  EXPECT_NE(alone.notes[0].find("no drawing"), std::string::npos) << alone.notes[0];
}

TEST(ImportIpa, RoomsFromTheTruthFurnitureFromTheDifference) {
  const fs::path dir = testing_util::ScratchDir();
  Image8 map(200, 100, 1, 255), gt(200, 100, 1, 0);
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 200; ++x) {
      const bool wall = x < 4 || x >= 196 || y < 4 || y >= 96 || (x >= 98 && x < 102 && (y < 40 || y >= 60));
      if (wall)
        map.at(x, y) = 0;
      else if (!(x >= 98 && x < 102))
        gt.at(x, y) = 255;
    }
  }
  Image8 furnished = map;
  for (int y = 20; y < 30; ++y) {
    for (int x = 20; x < 40; ++x) furnished.at(x, y) = 0;  // a 1 x 0.5 m desk
  }
  WritePng(dir / "Lab_scan.png", map);
  WritePng(dir / "Lab_scan_gt_segmentation.png", gt);
  WritePng(dir / "Lab_scan_furnitures.png", furnished);
  const ImportedPlan plan = ImportIpa(dir / "Lab_scan_furnitures.png");  // any sibling will do
  EXPECT_EQ(plan.name, "Lab_scan");
  ASSERT_EQ(plan.layout.rooms.size(), 2u);
  ExpectSimpleAndDisjoint(plan.layout);
  ASSERT_EQ(plan.layout.objects.size(), 1u);
  const ObjectInfo& desk = plan.layout.objects[0];
  EXPECT_NEAR(desk.size.x(), 1.0, 0.06);
  EXPECT_NEAR(desk.size.y(), 0.5, 0.06);
  EXPECT_GE(desk.size.z(), 0.4);
  EXPECT_LE(desk.size.z(), 1.2);
  EXPECT_EQ(PlanFiles(PlanSource::kIpa, dir), std::vector<fs::path>{dir / "Lab_scan.png"});
  fs::remove(dir / "Lab_scan_gt_segmentation.png");
  testing_util::ExpectFileError([&] { ImportIpa(dir / "Lab_scan.png"); }, "gt_segmentation");
}

TEST(ImportShared, RealPlansImportSimpleAndDisjoint) {
  const fs::path shared = fs::path(OPENPLACE_SHARED_DIR) / "data";
  int checked = 0, with_doors = 0;
  for (const auto& [source, folder] : {std::pair{PlanSource::kR2V, "r2v_lifull_floorplan_vectors"},
                                       std::pair{PlanSource::kCubiCasa, "cubicasa5k_roomtype_rasters"}}) {
    if (!fs::is_directory(shared / folder)) continue;
    const auto files = PlanFiles(source, shared / folder);
    ASSERT_GT(files.size(), 100u);
    int failed = 0, tried = 0;
    for (size_t i = 0; i < files.size(); i += files.size() / 20) {
      ++tried;
      try {
        const ImportedPlan plan = ImportPlan(source, files[i]);
        EXPECT_GE(plan.layout.rooms.size(), 1u) << files[i];
        ExpectSimpleAndDisjoint(plan.layout);
        ++checked;
        if (source == PlanSource::kCubiCasa) {
          ImportOptions options;
          options.partition_openings = true;
          const BuildingLayout opened = ImportPlan(source, files[i], options).layout;
          EXPECT_EQ(opened.rooms.size(), plan.layout.rooms.size()) << files[i];
          const bool drawn = opened.metadata.value("openings", "") == "img_partition";
          with_doors += drawn && opened.doors.size() > plan.layout.doors.size() ? 1 : 0;
        }
      } catch (const FileError& e) {
        ++failed;  // the issue allows up to 5 % (reported by `openplace import`)
        std::printf("import failed: %s\n", e.what());
      }
    }
    EXPECT_LE(failed, tried / 20 + 1);
    // Nearly every drawing fits its raster (596 of the 598 shared plans import with openings).
    if (source == PlanSource::kCubiCasa) {
      EXPECT_GE(with_doors, tried - failed - 1);
    }
  }
  if (checked == 0) GTEST_SKIP() << "no shared data at " << shared;
}

}  // namespace
}  // namespace openplace
