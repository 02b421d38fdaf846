#include "openplace/synth/synth.h"

#include <gtest/gtest.h>
#include "openplace/io/layout.h"

#include "openplace/testing/test_util.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <queue>
#include <set>

#include "openplace/geometry/polygon.h"
#include "openplace/io/ply.h"
#include "openplace/io/read.h"
#include "openplace/synth/catalogue.h"
#include "openplace/synth/double_height.h"
#include "openplace/synth/walls.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace::synth {
namespace {
namespace fs = std::filesystem;

fs::path Scratch() { return testing_util::ScratchDir(); }

SynthOptions SmallOptions(uint64_t seed, SamplingMode mode = SamplingMode::kScanner) {
  SynthOptions o;
  o.seed = seed;
  o.plan.floors = 2;
  o.plan.rooms_per_floor = 9;
  o.sampling.mode = mode;
  o.sampling.target_points = 150000;
  o.sampling.threads = 2;
  return o;
}

// Every cell centre of a fine raster over the floor's bounds lies in exactly
// one room polygon, and the polygons' areas add up to the footprint.
void ExpectTiling(const BuildingLayout& layout, int floor) {
  std::vector<const RoomInfo*> rooms;
  Box2 box{Vec2(1e300, 1e300), Vec2(-1e300, -1e300)};
  double area = 0;
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor != floor) continue;
    rooms.push_back(&r);
    const Box2 b = Bounds(r.polygon);
    box.min = box.min.cwiseMin(b.min);
    box.max = box.max.cwiseMax(b.max);
    area += Area(r.polygon);
    EXPECT_TRUE(IsSimple(r.polygon)) << "room " << r.id;
    EXPECT_GT(SignedArea(r.polygon), 0) << "room " << r.id << " is not counter-clockwise";
  }
  ASSERT_FALSE(rooms.empty());
  EXPECT_NEAR(area, box.Width() * box.Height(), 1e-6 * area) << "floor " << floor;
  const double step = 0.07;
  for (double y = box.min.y() + step / 2; y < box.max.y(); y += step) {
    for (double x = box.min.x() + step / 2; x < box.max.x(); x += step) {
      int inside = 0;
      for (const RoomInfo* r : rooms) inside += PointInPolygon(r->polygon, Vec2(x, y));
      ASSERT_EQ(inside, 1) << "floor " << floor << " at (" << x << ", " << y << ")";
    }
  }
}

void ExpectReachable(const BuildingLayout& layout, int floor) {
  std::map<int, std::vector<int>> links;
  std::vector<int> ids;
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor == floor) ids.push_back(r.id);
  }
  for (const DoorInfo& d : layout.doors) {
    if (d.floor != floor || d.room_b == 0) continue;
    links[d.room_a].push_back(d.room_b);
    links[d.room_b].push_back(d.room_a);
    // A door sits on the wall between its two rooms.
    EXPECT_LT(DistanceToBoundary(layout.FindRoom(d.room_a)->polygon, d.position), 1e-6);
    EXPECT_LT(DistanceToBoundary(layout.FindRoom(d.room_b)->polygon, d.position), 1e-6);
    if (!d.open) {
      EXPECT_GE(d.width, 0.8 - 1e-9);
      EXPECT_LE(d.width, 1.0 + 1e-9);
    }
  }
  std::set<int> seen = {ids[0]};
  std::queue<int> queue;
  queue.push(ids[0]);
  while (!queue.empty()) {
    const int cur = queue.front();
    queue.pop();
    for (int next : links[cur]) {
      if (seen.insert(next).second) queue.push(next);
    }
  }
  EXPECT_EQ(seen.size(), ids.size()) << "floor " << floor << ": some rooms cannot be reached through doors";
}

// The catalogue is compiled in from catalogue.json: it parses, its class ids
// are stable, and every furniture rule names categories that exist and places
// a grouped object after the one it stands beside.
TEST(Catalogue, TheBuiltInCatalogueIsConsistent) {
  const auto& catalogue = Catalogue();
  ASSERT_GE(catalogue.size(), 30u);
  // Known answers from the file: the first category and its first part, and
  // a part that stands proud of its object's box.
  EXPECT_EQ(catalogue[0].name, "bed");
  EXPECT_EQ(ClassOfCategory("bed"), kFirstObjectClass);
  EXPECT_EQ(catalogue[0].placement, Placement::kWall);
  EXPECT_FLOAT_EQ(catalogue[0].width_m.lo, 1.4f);
  EXPECT_FLOAT_EQ(catalogue[0].parts[0].y1, 0.97f);
  EXPECT_EQ(catalogue[0].parts[0].material, Material::kWoodLight);
  EXPECT_EQ(MaterialColor(Material::kWoodLight), (Rgb8{196, 160, 112}));
  EXPECT_EQ(MaterialColor(Material::kGreen), (Rgb8{60, 130, 55}));
  const CategorySpec* stove = FindCategory("stove");
  ASSERT_NE(stove, nullptr);
  EXPECT_TRUE(std::any_of(stove->parts.begin(), stove->parts.end(), [](const PartSpec& p) { return p.z1 > 1; }));
  std::set<std::string> names;
  for (const auto& c : catalogue) EXPECT_TRUE(names.insert(c.name).second) << "two categories named " << c.name;
  const auto classes = ClassNames();
  EXPECT_EQ(classes.size(), catalogue.size() + kFirstObjectClass);
  EXPECT_EQ(classes.at(kFirstObjectClass + int(catalogue.size()) - 1), catalogue.back().name);

  int furnished = 0;
  for (const std::string& type : RoomTypes()) {
    const auto& rules = FurnitureRules(type);
    if (!rules.empty()) ++furnished;
    std::set<std::string> placed;
    for (const auto& rule : rules) {
      EXPECT_NE(FindCategory(rule.category), nullptr) << type << ": " << rule.category;
      EXPECT_GT(rule.probability, 0.f);
      EXPECT_LE(rule.min_count, rule.max_count);
      if (!rule.group_with.empty()) {
        EXPECT_TRUE(placed.count(rule.group_with)) << type << ": " << rule.category << " is placed beside "
                                                   << rule.group_with << ", which comes later or never";
      }
      placed.insert(rule.category);
    }
  }
  EXPECT_GE(furnished, 8);
  EXPECT_TRUE(FurnitureRules("no such room").empty());
  ASSERT_FALSE(FurnitureRules("kitchen").empty());
  EXPECT_EQ(FurnitureRules("kitchen")[0].category, "refrigerator");
}

TEST(FloorPlan, ManySeedsTileReachAndUseTheRoomVocabulary) {
  const std::set<std::string> vocabulary(RoomTypes().begin(), RoomTypes().end());
  int l_shaped = 0, open_plans = 0;
  for (uint64_t seed = 1; seed <= 60; ++seed) {
    FloorPlanOptions options;
    options.floors = 1 + static_cast<int>(seed % 4);
    options.rooms_per_floor = 4 + static_cast<int>((seed * 7) % 27);
    Rng rng(seed);
    const BuildingLayout layout = GenerateFloorPlan(options, rng);
    ASSERT_EQ(static_cast<int>(layout.floors.size()), options.floors);
    for (const FloorInfo& f : layout.floors) {
      ExpectTiling(layout, f.index);
      ExpectReachable(layout, f.index);
      const double h = f.z_ceiling - f.z_floor;
      EXPECT_GE(h, 2.4);
      EXPECT_LE(h, 3.2);
      int rooms = 0, kitchens = 0;
      for (const RoomInfo& r : layout.rooms) {
        if (r.floor != f.index) continue;
        ++rooms;
        kitchens += r.type == "kitchen";
        EXPECT_TRUE(vocabulary.count(r.type)) << r.type;
        l_shaped += r.polygon.size() > 4;
        if (r.type == "bathroom" || r.type == "closet") {
          const Box2 b = Bounds(r.polygon);
          EXPECT_LT(Area(r.polygon), 12.0)
              << "seed " << seed << " " << r.type << " " << b.Width() << " x " << b.Height();
        }
      }
      EXPECT_EQ(rooms, options.rooms_per_floor) << "seed " << seed;
      if (f.index == 0) {
        EXPECT_EQ(kitchens, 1) << "seed " << seed << ": the ground floor is a dwelling";
      }
    }
    for (const DoorInfo& d : layout.doors) open_plans += d.open;
  }
  EXPECT_GT(l_shaped, 10);
  EXPECT_GT(open_plans, 5);
}

TEST(Synth, SameSeedSameBytesDifferentSeedDifferentBytes) {
  const fs::path dir = Scratch();
  SynthOptions a = SmallOptions(11);
  a.sampling.threads = 1;
  SynthOptions b = SmallOptions(11);
  b.sampling.threads = 2;  // thread count must not matter
  WriteSynthOutput(dir / "a", Synthesize(a));
  WriteSynthOutput(dir / "b", Synthesize(b));
  WriteSynthOutput(dir / "c", Synthesize(SmallOptions(12)));
  for (const char* f : {"scan.ply", "truth.json", "scan.labels.json"}) {
    EXPECT_EQ(ReadFileToString(dir / "a" / f), ReadFileToString(dir / "b" / f)) << f;
  }
  EXPECT_NE(ReadFileToString(dir / "a" / "scan.ply"), ReadFileToString(dir / "c" / "scan.ply"));
  const PointCloud cloud = ReadPointCloud(dir / "a" / "scan.ply");
  EXPECT_EQ(cloud.size(), 150000u);  // --points is exact
  EXPECT_EQ(cloud.class_names.at(kClassWall), "wall");
  EXPECT_EQ(ReadLayout(dir / "a" / "truth.json").rooms.size(), 18u);
}

// Every point lies within the building, and (noise-free) on a surface of the
// class it is labelled with.
void ExpectPointsOnLabelledSurfaces(SamplingMode mode) {
  SynthOptions options = SmallOptions(5, mode);
  options.sampling.noise_m = 0;
  options.sampling.target_points = 60000;
  const SynthResult result = Synthesize(options);
  const Scene scene = BuildScene(result.truth, result.scene_options, DeriveSeed(options.seed, 4));
  // Bounds from the truth alone: polygons grown by a wall, floors to ceilings.
  Box2 box{Vec2(1e300, 1e300), Vec2(-1e300, -1e300)};
  for (const RoomInfo& r : result.truth.rooms) {
    box.min = box.min.cwiseMin(Bounds(r.polygon).min);
    box.max = box.max.cwiseMax(Bounds(r.polygon).max);
  }
  const double grow = result.scene_options.exterior_wall_thickness_m / 2 + 0.06;
  const double z_lo = result.truth.floors.front().z_floor - 0.16, z_hi = result.truth.floors.back().z_ceiling + 0.16;
  std::map<int, int> floor_of_z;
  size_t checked = 0, on_surface = 0, outliers = 0;
  for (size_t i = 0; i < result.cloud.size(); ++i) {
    const Eigen::Vector3f& p = result.cloud.positions[i];
    ASSERT_GE(p.x(), box.min.x() - grow);
    ASSERT_LE(p.x(), box.max.x() + grow);
    ASSERT_GE(p.y(), box.min.y() - grow);
    ASSERT_LE(p.y(), box.max.y() + grow);
    ASSERT_GE(p.z(), z_lo);
    ASSERT_LE(p.z(), z_hi);
    const int32_t label = result.cloud.labels[i];
    if (label == kClassUnknown) {
      ++outliers;
      continue;
    }
    if (i % 7 != 0) continue;  // a sample keeps the test fast
    ++checked;
    bool found = false;
    for (const FloorScene& fs : scene.floors) {
      for (const Solid& s : fs.solids) {
        if (s.label == label && s.instance == result.cloud.instances[i] &&
            DistanceToSurface(s, fs.slab_polygons, p) < 2e-3f) {
          found = true;
          break;
        }
      }
      if (found) break;
    }
    on_surface += found;
  }
  EXPECT_GT(checked, 5000u);
  EXPECT_EQ(on_surface, checked);
  EXPECT_NEAR(static_cast<double>(outliers) / result.cloud.size(), options.sampling.outlier_fraction, 0.001);
}

TEST(Synth, ScannerPointsLieOnTheSurfaceOfTheirLabel) { ExpectPointsOnLabelledSurfaces(SamplingMode::kScanner); }
TEST(Synth, UniformPointsLieOnTheSurfaceOfTheirLabel) { ExpectPointsOnLabelledSurfaces(SamplingMode::kUniform); }

TEST(Synth, ScannerSeesOnlyVisibleSurfaces) {
  // Uniform sampling covers the tops of wardrobes and the floor under beds
  // alike; a scanner at 1.1-1.7 m sees neither the floor under a bed nor the
  // top of a 2 m wardrobe.
  SynthOptions options = SmallOptions(8);
  options.sampling.noise_m = 0;
  const SynthResult scan = Synthesize(options);
  size_t under_bed = 0, floor_points = 0;
  for (size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.cloud.labels[i] != kClassFloor) continue;
    ++floor_points;
    const Eigen::Vector3f& p = scan.cloud.positions[i];
    for (const ObjectInfo& o : scan.truth.objects) {
      if (o.category != "bed" || std::abs(p.z() - (o.center.z() - o.size.z() / 2)) > 0.05) continue;
      const OrientedRect r{Vec2(o.center.x(), o.center.y()), Vec2(o.size.x() / 2 - 0.1, o.size.y() / 2 - 0.1), o.yaw};
      const Vec2 d = Vec2(p.x(), p.y()) - r.center;
      const Vec2 u(std::cos(o.yaw), std::sin(o.yaw));
      if (std::abs(d.dot(u)) < r.half_size.x() && std::abs(d.dot(Vec2(-u.y(), u.x()))) < r.half_size.y()) ++under_bed;
    }
  }
  EXPECT_GT(floor_points, 10000u);
  EXPECT_EQ(under_bed, 0u);
}

TEST(Synth, FurnitureStaysInItsRoomAndClearOfDoors) {
  for (uint64_t seed = 20; seed < 32; ++seed) {
    FloorPlanOptions plan;
    plan.rooms_per_floor = 6 + static_cast<int>(seed % 10);
    Rng rng(seed);
    BuildingLayout layout = GenerateFloorPlan(plan, rng);
    FurnishOptions furnish;
    Rng frng(seed + 100);
    FurnishRooms(layout, furnish, frng);
    ASSERT_GT(layout.objects.size(), layout.rooms.size());
    for (const ObjectInfo& o : layout.objects) {
      const RoomInfo* room = layout.FindRoom(o.room);
      ASSERT_NE(room, nullptr);
      const OrientedRect foot{Vec2(o.center.x(), o.center.y()), Vec2(o.size.x() / 2, o.size.y() / 2), o.yaw};
      EXPECT_TRUE(RectInsidePolygon(foot, room->polygon)) << o.category << " leaves room " << room->id;
      for (const DoorInfo& d : layout.doors) {
        if (d.open || d.floor != room->floor) continue;
        // The opening itself and half a metre in front of it are free.
        const OrientedRect gap{d.position, Vec2(d.width / 2, 0.5), 0};
        OrientedRect aligned = gap;
        for (size_t k = 0; k < room->polygon.size(); ++k) {
          const Vec2 a = room->polygon[k], b = room->polygon[(k + 1) % room->polygon.size()];
          if (DistanceToSegment(a, b, d.position) < 1e-6) aligned.yaw = std::atan2((b - a).y(), (b - a).x());
        }
        EXPECT_FALSE(RectsOverlap(foot, aligned)) << o.category << " blocks a door of room " << room->id;
      }
    }
  }
}

TEST(Synth, LayoutRoundTripRebuildsTheSameRooms) {
  const fs::path dir = Scratch();
  SynthOptions options = SmallOptions(9);
  options.sampling.target_points = 20000;
  const SynthResult first = Synthesize(options);
  WriteLayout(dir / "layout.json", first.truth);
  const BuildingLayout layout = ReadLayout(dir / "layout.json");
  const SynthResult second = Synthesize(options, &layout);
  ASSERT_EQ(second.truth.rooms.size(), first.truth.rooms.size());
  for (size_t i = 0; i < first.truth.rooms.size(); ++i) {
    EXPECT_EQ(second.truth.rooms[i].type, first.truth.rooms[i].type);
    EXPECT_NEAR(Area(second.truth.rooms[i].polygon), Area(first.truth.rooms[i].polygon), 1e-2);
  }
  EXPECT_EQ(second.truth.doors.size(), first.truth.doors.size());      // no door had to be added
  EXPECT_EQ(second.truth.objects.size(), first.truth.objects.size());  // objects kept, not re-drawn
  EXPECT_EQ(second.cloud.size(), 20000u);
}

TEST(Synth, LayoutWithoutDoorsOrFurnitureGetsBoth) {
  // Two rooms side by side and one behind: no doors, no objects given.
  BuildingLayout layout;
  layout.rooms.push_back({1, 0, "bedroom", {}, RectPolygon(0, 0, 4, 4)});
  layout.rooms.push_back({2, 0, "kitchen", {}, RectPolygon(4, 0, 8, 4)});
  layout.rooms.push_back({3, 0, "bathroom", {}, RectPolygon(0, 4, 3, 6)});
  layout.rooms.push_back({4, 0, "living room", {}, RectPolygon(3, 4, 8, 6)});
  SynthOptions options = SmallOptions(2);
  options.sampling.target_points = 30000;
  const SynthResult result = Synthesize(options, &layout);
  ASSERT_EQ(result.truth.floors.size(), 1u);
  ExpectReachable(result.truth, 0);
  std::set<std::string> categories;
  for (const ObjectInfo& o : result.truth.objects) categories.insert(o.category);
  EXPECT_TRUE(categories.count("bed"));
  EXPECT_TRUE(categories.count("toilet"));
  EXPECT_TRUE(categories.count("refrigerator"));
}

TEST(Synth, AnOpenPlanRoomHoldsTheFurnitureOfEachOfItsTypes) {
  // CubiCasa's living rooms are its living and dining rooms: one region, both types.
  BuildingLayout layout;
  layout.rooms.push_back({1, 0, "living room", {"living room", "dining room"}, RectPolygon(0, 0, 6, 5)});
  layout.rooms.push_back({2, 0, "bedroom", {}, RectPolygon(6, 0, 10, 5)});
  FurnishOptions furnish;
  std::map<int, std::set<std::string>> in_room;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    BuildingLayout furnished = layout;
    Rng rng(seed);
    FurnishRooms(furnished, furnish, rng);
    for (const ObjectInfo& o : furnished.objects) in_room[o.room].insert(o.category);
  }
  for (const char* c : {"sofa", "dining table", "chair"}) EXPECT_TRUE(in_room[1].count(c)) << c;
  EXPECT_TRUE(in_room[2].count("bed"));
  for (const char* c : {"sofa", "dining table"}) EXPECT_FALSE(in_room[2].count(c)) << c;
}

TEST(Synth, LayoutsFarFromTheOriginOrWithAbsurdCornersAreRefused) {
  // A corner at -1e308 is finite but makes areas infinite (it gave "inf m^2"
  // and NaN points): the layout reader refuses coordinates beyond 10^8 m,
  // and synth wants rooms within 100 km of the origin (float32 scans).
  const std::filesystem::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "absurd.json",
                           "{\"rooms\": [{\"id\": 1, \"polygon\": [[-1e308, 0], [4, 0], [4, 4], [0, 4]]}]}");
  testing_util::ExpectFileError([&] { ReadLayout(dir / "absurd.json"); }, "beyond 10^8 m");
  BuildingLayout far;
  far.rooms.push_back({1, 0, "bedroom", {}, RectPolygon(5e5, 0, 5e5 + 4, 4)});
  SynthOptions options = SmallOptions(2);
  options.sampling.target_points = 10000;
  try {
    Synthesize(options, &far);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("re-centred"), std::string::npos) << e.what();
  }
}

TEST(Walls, InteriorPiecesAreSharedExteriorPiecesAreNot) {
  BuildingLayout layout;
  layout.rooms.push_back({1, 0, "a", {}, RectPolygon(0, 0, 4, 3)});
  layout.rooms.push_back({2, 0, "b", {}, RectPolygon(4, 0, 6, 3)});
  layout.rooms.push_back({3, 0, "c", {}, RectPolygon(0, 3, 6, 5)});  // spans both: its lower edge is cut at x = 4
  const auto pieces = WallPieces(layout, 0);
  double interior = 0, exterior = 0;
  for (const WallPiece& p : pieces) (p.exterior() ? exterior : interior) += p.Length();
  EXPECT_NEAR(interior, 3 + 4 + 2, 1e-9);    // a|b, a|c, b|c
  EXPECT_NEAR(exterior, 2 * (6 + 5), 1e-9);  // the outline
  EXPECT_NEAR(SharedBoundary(layout.rooms[0].polygon, layout.rooms[2].polygon).front().Length(), 4.0, 1e-9);
}

// The double-height room rises to the ceiling of the storey above, which
// keeps rooms only beside it, all still reachable; the layout file keeps it.
TEST(Synth, ADoubleHeightRoomLeavesAVoidAboveIt) {
  int made = 0;
  for (uint64_t seed = 501; seed <= 506; ++seed) {
    Rng rng(seed);
    BuildingLayout layout = GenerateFloorPlan(
        [] {
          FloorPlanOptions o;
          o.floors = 2;
          return o;
        }(),
        rng);
    const BuildingLayout before = layout;
    Rng room_rng(seed + 100);
    const int id = AddDoubleHeightRoom(layout, FloorPlanOptions{}, room_rng);
    if (id == 0) {
      EXPECT_EQ(layout.rooms.size(), before.rooms.size());
      continue;
    }
    ++made;
    const RoomInfo* tall = layout.FindRoom(id);
    ASSERT_NE(tall, nullptr);
    EXPECT_EQ(tall->floor, 0);
    ASSERT_TRUE(tall->z_ceiling.has_value());
    EXPECT_DOUBLE_EQ(*tall->z_ceiling, layout.floors[1].z_ceiling);
    // No room of the floor above covers a point of the tall room; together
    // they cover the rest of the upper floor's footprint but for the slivers
    // too small to be rooms.
    const Box2 box = Bounds(tall->polygon);
    double upper_area = 0, upper_before = 0;
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor != 1) continue;
      upper_area += Area(r.polygon);
      for (double y = box.min.y() + 0.05; y < box.max.y(); y += 0.1)
        for (double x = box.min.x() + 0.05; x < box.max.x(); x += 0.1)
          EXPECT_FALSE(PointInPolygon(tall->polygon, Vec2(x, y)) && PointInPolygon(r.polygon, Vec2(x, y)))
              << "room " << r.id << " over the void at " << x << ", " << y;
    }
    for (const RoomInfo& r : before.rooms) upper_before += r.floor == 1 ? Area(r.polygon) : 0.0;
    EXPECT_LE(upper_area, upper_before - Area(tall->polygon) + 1e-6);
    // At most two slivers dropped, one each side: under 1.5 m^2, or under
    // 1 m wide across the strip.
    const double box_area = box.Width() * box.Height();
    EXPECT_GE(upper_area, upper_before - box_area - 2 * std::max(1.5, 1.0 * box.Height()) - 1e-6);
    // Every upper room is reached by doors from the corridor.
    std::map<int, std::vector<int>> links;
    for (const DoorInfo& d : layout.doors) {
      if (d.floor != 1 || d.room_b == 0) continue;
      links[d.room_a].push_back(d.room_b);
      links[d.room_b].push_back(d.room_a);
    }
    int corridor = 0, upper = 0;
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor != 1) continue;
      ++upper;
      if (r.type == "corridor") corridor = r.id;
    }
    std::set<int> reached = {corridor};
    std::queue<int> queue;
    queue.push(corridor);
    while (!queue.empty()) {
      const int r = queue.front();
      queue.pop();
      for (int n : links[r])
        if (reached.insert(n).second) queue.push(n);
    }
    EXPECT_EQ(static_cast<int>(reached.size()), upper);
    // The layout file keeps the tall room's ceiling.
    const fs::path path = Scratch() / "double_height.json";
    WriteLayout(path, layout);
    const BuildingLayout read = ReadLayout(path);
    ASSERT_TRUE(read.FindRoom(id)->z_ceiling.has_value());
    EXPECT_NEAR(*read.FindRoom(id)->z_ceiling, *tall->z_ceiling, 1e-3);
  }
  EXPECT_GE(made, 4);
}

// A cavity wall is two leaves with a hollow between them: where the solid
// wall of the same thickness fills its centre line, the cavity wall leaves it
// empty and fills both leaves; walls too thin for two leaves stay solid.
TEST(Synth, CavityWallsAreTwoLeavesAroundAHollow) {
  Rng rng(31);
  const BuildingLayout layout = GenerateFloorPlan(FloorPlanOptions{}, rng);
  SceneOptions solid;
  solid.interior_wall_thickness_m = 0.12;  // thinner than 0.15 + 2 leaves: stays solid
  solid.exterior_wall_thickness_m = 0.45;
  SceneOptions cavity = solid;
  cavity.wall_cavity_m = 0.15;
  const Scene a = BuildScene(layout, solid, 1), b = BuildScene(layout, cavity, 1);
  const FloorInfo& floor = layout.floors[0];
  const double leaf_offset = 0.5 * (0.15 + 0.5 * (0.45 - 0.15));  // centre of a leaf from the centre line
  int exterior_checked = 0, interior_checked = 0;
  for (const WallPiece& piece : WallPieces(layout, 0)) {
    const Vec2 u = (piece.b - piece.a) / piece.Length(), normal(-u.y(), u.x());
    for (double share : {0.3, 0.5, 0.7}) {
      const Vec2 c = piece.a + (piece.b - piece.a) * share;
      const auto at = [&](const Vec2& q) {
        return Eigen::Vector3f(float(q.x()), float(q.y()), float(floor.z_floor + 0.4));
      };
      if (!a.floors[0].InsideAnySolid(at(c), 0.01f, -1)) continue;  // a door here
      if (piece.exterior()) {
        EXPECT_FALSE(b.floors[0].InsideAnySolid(at(c), 0.01f, -1)) << "hollow at " << c.transpose();
        EXPECT_TRUE(b.floors[0].InsideAnySolid(at(c + normal * leaf_offset), 0.01f, -1));
        EXPECT_TRUE(b.floors[0].InsideAnySolid(at(c - normal * leaf_offset), 0.01f, -1));
        ++exterior_checked;
      } else {
        EXPECT_TRUE(b.floors[0].InsideAnySolid(at(c), 0.01f, -1)) << "a thin wall stays solid";
        ++interior_checked;
      }
    }
  }
  EXPECT_GT(exterior_checked, 10);
  EXPECT_GT(interior_checked, 10);
  EXPECT_GT(b.floors[0].solids.size(), a.floors[0].solids.size());
}

// Rounded and chamfered corners cut the building's four outer corners out
// of its corner rooms: the cut areas are known, and only corner rooms change.
TEST(Synth, CornerCutsTakeTheirKnownAreasFromTheCornerRoomsOnly) {
  SynthOptions plain = SmallOptions(21);
  plain.sampling.target_points = 20000;
  const SynthResult base = Synthesize(plain);
  const double r = 1.2;
  // A quarter circle in 16 chords leaves r^2 - 8 r^2 sin(pi / 32) outside
  // it (its corner); a 45-degree cut r^2 / 2.
  for (const auto& [arc, cut_per_corner] :
       {std::pair{true, r * r - 8 * r * r * std::sin(3.14159265358979323846 / 32)}, std::pair{false, 0.5 * r * r}}) {
    SynthOptions options = plain;
    (arc ? options.corner_arc_m : options.corner_chamfer_m) = r;
    const SynthResult cut = Synthesize(options);
    ASSERT_EQ(cut.truth.rooms.size(), base.truth.rooms.size());
    for (const FloorInfo& floor : base.truth.floors) {
      // The corners to cut: room vertices at the floor's box corners whose
      // two edges are at least r + 0.5 m long (shorter ones stay square).
      Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
      for (const RoomInfo& room : base.truth.rooms) {
        if (room.floor != floor.index) continue;
        for (const Vec2& v : room.polygon) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      }
      const Vec2 corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
      double before = 0, after = 0;
      int qualifying = 0, changed = 0;
      for (size_t i = 0; i < base.truth.rooms.size(); ++i) {
        const Polygon2& polygon = base.truth.rooms[i].polygon;
        if (base.truth.rooms[i].floor != floor.index) continue;
        before += Area(polygon);
        after += Area(cut.truth.rooms[i].polygon);
        changed += polygon.size() != cut.truth.rooms[i].polygon.size() ? 1 : 0;
        EXPECT_TRUE(IsSimple(cut.truth.rooms[i].polygon)) << "room " << cut.truth.rooms[i].id;
        for (size_t k = 0; k < polygon.size(); ++k) {
          const Vec2 v = polygon[k], prev = polygon[(k + polygon.size() - 1) % polygon.size()],
                     next = polygon[(k + 1) % polygon.size()];
          bool at_corner = false;
          for (const Vec2& c : corners) at_corner |= (v - c).norm() < 1e-6;
          qualifying += at_corner && (prev - v).norm() >= r + 0.5 && (next - v).norm() >= r + 0.5 ? 1 : 0;
        }
      }
      EXPECT_GE(qualifying, 1) << "floor " << floor.index;
      EXPECT_NEAR(before - after, qualifying * cut_per_corner, 1e-9)
          << (arc ? "arc" : "chamfer") << ", floor " << floor.index;
      EXPECT_GE(changed, 1);
      EXPECT_LE(changed, qualifying);
    }
  }
  SynthOptions both = plain;
  both.corner_arc_m = both.corner_chamfer_m = 1;
  EXPECT_THROW(Synthesize(both), Error);
}

TEST(Synth, OptionsAreChecked) {
  SynthOptions options;
  options.plan.rooms_per_floor = 2;
  EXPECT_THROW(Synthesize(options), Error);
  options = SynthOptions();
  options.sampling.noise_m = -1;
  EXPECT_THROW(Synthesize(options), Error);
  options = SynthOptions();
  options.wall_cavity_m = 0.5;
  EXPECT_THROW(Synthesize(options), Error);
}

}  // namespace
}  // namespace openplace::synth
