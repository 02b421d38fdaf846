#include "openplace/plans/import.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "openplace/io/png.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"

namespace openplace {
namespace fs = std::filesystem;

namespace {
constexpr EnumName<PlanSource> kPlanSourceNames[] = {
    {PlanSource::kR2V, "r2v"}, {PlanSource::kCubiCasa, "cubicasa"}, {PlanSource::kIpa, "ipa"}};
}  // namespace

PlanSource ParsePlanSource(const std::string& name) {
  return ParseEnumName<PlanSource>(kPlanSourceNames, name, "plan source");
}

std::string PlanSourceName(PlanSource source) { return std::string(NameOfEnum<PlanSource>(kPlanSourceNames, source)); }

void ImportOptions::Check() const {
  raster.Check();
  Require(cell_m > 0.005 && cell_m < 1, "import: cell size must be in (0.005, 1) m");
  Require(door_width_m > 0.2 && door_width_m < 3, "import: door width must be in (0.2, 3) m");
  Require(wall_thickness_m > 0.02 && wall_thickness_m < 1, "import: wall thickness must be in (0.02, 1) m");
  Require(median_bedroom_m2 > 1 && median_room_m2 > 1, "import: median room areas must exceed 1 m^2");
  Require(min_wall_agreement >= 0 && min_wall_agreement <= 1, "import: the wall agreement must be in [0, 1]");
  openings.Check();
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Cells within `half_width` of the segment ab (metres) get `value`.
void DrawSegment(Grid<uint8_t>& grid, const Vec2& a, const Vec2& b, double half_width, uint8_t value) {
  const GridSpec& s = grid.spec;
  const int x0 = std::max(0, s.CellX(std::min(a.x(), b.x()) - half_width) - 1);
  const int x1 = std::min(s.width - 1, s.CellX(std::max(a.x(), b.x()) + half_width) + 1);
  const int y0 = std::max(0, s.CellY(std::min(a.y(), b.y()) - half_width) - 1);
  const int y1 = std::min(s.height - 1, s.CellY(std::max(a.y(), b.y()) + half_width) + 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (DistanceToSegment(a, b, s.CellCenter(x, y)) <= half_width) grid.at(x, y) = value;
    }
  }
}

// R2V room labels and icons in the layout's vocabulary (docs/PLANS.md).
std::string R2VRoomType(const std::string& label) {
  static const std::map<std::string, std::string> types = {
      {"living_room", "living room"}, {"kitchen", "kitchen"},   {"bedroom", "bedroom"},
      {"bathroom", "bathroom"},       {"restroom", "bathroom"}, {"washing_room", "laundry room"},
      {"closet", "closet"},           {"balcony", "balcony"},   {"corridor", "corridor"},
      {"PS", "pipe space"},           {"stairs", "stairs"}};
  const auto it = types.find(label);
  return it == types.end() ? "" : it->second;
}

struct Fixture {
  const char* category;
  double height_m;
};

const Fixture* R2VFixture(const std::string& icon) {
  static const std::map<std::string, Fixture> fixtures = {{"cooking_counter", {"counter", 0.9}},
                                                          {"washing_basin", {"washbasin", 0.85}},
                                                          {"bathtub", {"bathtub", 0.58}},
                                                          {"toilet", {"toilet", 0.8}}};
  const auto it = fixtures.find(icon);
  return it == fixtures.end() ? nullptr : &it->second;
}

// Free space -> outside (components touching the border) and room regions.
void RegionsFromFree(const Grid<uint8_t>& wall, RasterPlan& plan) {
  Grid<int32_t> key(wall.spec, 0);
  for (size_t c = 0; c < key.size(); ++c) key.data[c] = wall.data[c] ? 0 : 1;
  int count = 0;
  LabelGrid components = ComponentsByKey(key, &count);
  std::vector<bool> outside(size_t(count) + 1, false);
  const GridSpec& s = wall.spec;
  for (int x = 0; x < s.width; ++x)
    outside[size_t(components.at(x, 0))] = outside[size_t(components.at(x, s.height - 1))] = true;
  for (int y = 0; y < s.height; ++y)
    outside[size_t(components.at(0, y))] = outside[size_t(components.at(s.width - 1, y))] = true;
  for (int32_t& v : components.data)
    if (v && outside[size_t(v)]) v = 0;
  plan.regions = std::move(components);
  plan.wall = wall;
}

}  // namespace

namespace {

// One line of an R2V annotation: a box (or a wall segment) and its category.
struct R2VItem {
  double x0, y0, x1, y1;
  std::string category;
};

std::vector<R2VItem> ReadR2VItems(const fs::path& path) {
  std::vector<R2VItem> items;
  const std::string text = ReadFileToString(path, size_t(1) << 26);
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    R2VItem it;
    if (!(fields >> it.x0 >> it.y0 >> it.x1 >> it.y1 >> it.category)) {
      throw FileError(path.string() + ":" + std::to_string(number),
                      "not an R2V line (x_min y_min x_max y_max category ...)");
    }
    if (!std::isfinite(it.x0 + it.y0 + it.x1 + it.y1) || std::abs(it.x0) > 1e6 || std::abs(it.y0) > 1e6 ||
        std::abs(it.x1) > 1e6 || std::abs(it.y1) > 1e6) {
      throw FileError(path.string() + ":" + std::to_string(number), "coordinates out of range");
    }
    items.push_back(it);
  }
  return items;
}

// Pixels to metres: x from the walls' left edge, y flipped from their top edge.
struct R2VFrame {
  double min_x = 1e300, min_y = 1e300, max_x = -1e300, max_y = -1e300;  // the walls' bounds, pixels
  double m_per_px = 0;
  int walls = 0;
  std::string method;  // how the scale was found
  Vec2 operator()(double x, double y) const { return Vec2((x - min_x) * m_per_px, (max_y - y) * m_per_px); }
};

// Scale: the median of the estimates the plan offers. R2V's "door" also
// marks wide sliding doors and openings, so doors are measured at their lower
// quartile (the hinged doors of toilets and bathrooms, ~0.8 m); a bathtub is
// ~1.4 m long and a toilet's box ~0.85 m (sizes checked against each other
// over 374 plans that have all three: tub / door-quartile 1.74, toilet /
// door-quartile 1.08). Without any, 0.02 m per pixel, with a note.
R2VFrame R2VScale(const std::vector<R2VItem>& items, const fs::path& path, const ImportOptions& options,
                  ImportedPlan& out) {
  R2VFrame frame;
  std::vector<double> doors, tubs, toilets;
  for (const R2VItem& it : items) {
    const double long_side = std::max(std::abs(it.x1 - it.x0), std::abs(it.y1 - it.y0));
    if (it.category == "door") doors.push_back(std::hypot(it.x1 - it.x0, it.y1 - it.y0));
    if (it.category == "bathtub") tubs.push_back(long_side);
    if (it.category == "toilet") toilets.push_back(long_side);
    if (it.category == "wall") {
      ++frame.walls;
      frame.min_x = std::min({frame.min_x, it.x0, it.x1});
      frame.max_x = std::max({frame.max_x, it.x0, it.x1});
      frame.min_y = std::min({frame.min_y, it.y0, it.y1});
      frame.max_y = std::max({frame.max_y, it.y0, it.y1});
    }
  }
  if (frame.walls < 3) throw FileError(path.string(), "fewer than 3 wall segments: not a floor plan");
  std::vector<double> estimates;
  std::string& method = frame.method;
  if (doors.size() >= 2) {
    std::sort(doors.begin(), doors.end());
    const double quartile = doors[doors.size() / 4];
    if (quartile > 2) {
      estimates.push_back(options.door_width_m / quartile);
      method += "door lower quartile = " + std::to_string(options.door_width_m) + " m; ";
    }
  }
  if (!tubs.empty() && Median(tubs) > 2) {
    estimates.push_back(1.4 / Median(tubs));
    method += "bathtub = 1.4 m; ";
  }
  if (!toilets.empty() && Median(toilets) > 2) {
    estimates.push_back(0.85 / Median(toilets));
    method += "toilet = 0.85 m; ";
  }
  if (!estimates.empty()) {
    frame.m_per_px = Median(estimates);
    method =
        "median of " + std::to_string(estimates.size()) + " estimates (" + method.substr(0, method.size() - 2) + ")";
  } else {
    frame.m_per_px = 0.02;
    method = "assumed 0.02 m per pixel (no doors, bathtubs or toilets to measure)";
    out.notes.push_back(out.name + ": " + method);
  }
  return frame;
}

// Room labels: the region under the label box's centre, else the region
// covering most of the box.
void LabelR2VRegions(const std::vector<R2VItem>& items, const R2VFrame& world, RasterPlan& plan) {
  const GridSpec& spec = plan.spec;
  for (const R2VItem& it : items) {
    const std::string type = R2VRoomType(it.category);
    if (type.empty()) continue;
    const Vec2 a = world(it.x0, it.y0), b = world(it.x1, it.y1);
    int id = RoomAt(plan.regions, 0.5 * (a + b));
    if (id == 0) {
      std::map<int, int> votes;
      for (int y = spec.CellY(std::min(a.y(), b.y())); y <= spec.CellY(std::max(a.y(), b.y())); ++y) {
        for (int x = spec.CellX(std::min(a.x(), b.x())); x <= spec.CellX(std::max(a.x(), b.x())); ++x) {
          if (spec.Contains(x, y) && plan.regions.at(x, y)) ++votes[plan.regions.at(x, y)];
        }
      }
      int best = 0;
      for (const auto& [rid, n] : votes)
        if (n > best) best = n, id = rid;
    }
    if (id == 0) continue;
    auto& list = plan.types[id];
    if (std::find(list.begin(), list.end(), type) == list.end()) list.push_back(type);
  }
}

// Doors: the rooms on either side of each door segment.
void AddR2VDoors(const std::vector<R2VItem>& items, const R2VFrame& world, const LabelGrid& rooms,
                 BuildingLayout& layout) {
  for (const R2VItem& it : items) {
    if (it.category != "door") continue;
    const Vec2 a = world(it.x0, it.y0), b = world(it.x1, it.y1);
    const double length = (b - a).norm();
    if (length < 0.3) continue;
    const Vec2 c = 0.5 * (a + b), n = Vec2(-(b - a).y(), (b - a).x()) / length;
    const int r1 = RoomAt(rooms, c + 0.3 * n), r2 = RoomAt(rooms, c - 0.3 * n);
    if (r1 == r2 || (r1 == 0 && r2 == 0)) continue;
    DoorInfo door;
    door.floor = 0;
    door.room_a = r1 ? r1 : r2;
    door.room_b = r1 ? r2 : 0;
    door.position = c;
    door.width = std::clamp(length, 0.6, 2.0);
    layout.doors.push_back(door);
  }
}

// Fixtures as objects, in the room that holds their centre; returns how many.
int AddR2VFixtures(const std::vector<R2VItem>& items, const R2VFrame& world, const LabelGrid& rooms,
                   BuildingLayout& layout) {
  int next_object = 1, fixtures = 0;
  for (const R2VItem& it : items) {
    const Fixture* f = R2VFixture(it.category);
    if (f == nullptr) continue;
    const Vec2 a = world(it.x0, it.y0), b = world(it.x1, it.y1);
    ObjectInfo o;
    o.room = RoomAt(rooms, 0.5 * (a + b));
    if (o.room == 0) continue;
    o.id = next_object++;
    o.category = f->category;
    o.center = {0.5 * (a.x() + b.x()), 0.5 * (a.y() + b.y()), 0.5 * f->height_m};
    o.size = {std::max(0.2, std::abs(b.x() - a.x())), std::max(0.2, std::abs(b.y() - a.y())), f->height_m};
    layout.objects.push_back(o);
    ++fixtures;
  }
  return fixtures;
}

}  // namespace

ImportedPlan ImportR2V(const fs::path& path, const ImportOptions& options) {
  options.Check();
  const std::vector<R2VItem> items = ReadR2VItems(path);
  ImportedPlan out;
  out.name = path.stem().string();
  const R2VFrame world = R2VScale(items, path, options, out);
  const double margin = 1.0;
  GridSpec spec;
  spec.cell_m = options.cell_m;
  spec.origin_x = -margin;
  spec.origin_y = -margin;
  spec.width = int(std::ceil(((world.max_x - world.min_x) * world.m_per_px + 2 * margin) / spec.cell_m));
  spec.height = int(std::ceil(((world.max_y - world.min_y) * world.m_per_px + 2 * margin) / spec.cell_m));
  if (size_t(spec.width) * spec.height > (size_t(1) << 26)) {
    throw FileError(path.string(), "plan of " + std::to_string((world.max_x - world.min_x) * world.m_per_px) +
                                       " m is too large to rasterise");
  }
  Grid<uint8_t> wall(spec, 0);
  for (const R2VItem& it : items) {
    if (it.category == "wall") DrawSegment(wall, world(it.x0, it.y0), world(it.x1, it.y1), 0.06, 1);
  }
  RasterPlan plan;
  plan.spec = spec;
  RegionsFromFree(wall, plan);
  LabelR2VRegions(items, world, plan);
  RasterPlanResult raster = LayoutFromRaster(plan, options.raster);
  out.layout = std::move(raster.layout);
  AddR2VDoors(items, world, raster.rooms, out.layout);
  const int fixtures = AddR2VFixtures(items, world, raster.rooms, out.layout);
  out.layout.objects_given = true;
  out.layout.metadata = {{"source", "r2v"},
                         {"file", path.filename().string()},
                         {"scale_m_per_px", world.m_per_px},
                         {"scale_method", world.method},
                         {"walls", world.walls},
                         {"doors", out.layout.doors.size()},
                         {"fixtures", fixtures},
                         {"dropped_small_regions", raster.dropped_small},
                         {"merged_enclosed_regions", raster.merged_enclosed},
                         {"split_around_regions", raster.split_around},
                         {"furnish", "rooms without objects"}};
  if (out.layout.rooms.empty()) throw FileError(path.string(), "no enclosed room found between the walls");
  return out;
}

namespace {

// The commonest short run of wall pixels (class 2) along every other row and
// column: the typical wall thickness, in pixels (0 when there is no wall).
int TypicalWallRun(const Image8& image) {
  std::map<int, int> runs;
  const auto count_runs = [&](int lines, int length, bool along_rows) {
    for (int line = 0; line < lines; line += 2) {
      int run = 0;
      for (int i = 0; i <= length; ++i) {
        if (i < length && int(image.at(along_rows ? i : line, along_rows ? line : i)) == 2) {
          ++run;
        } else if (run > 0) {
          if (run >= 2 && run < 60) ++runs[run];
          run = 0;
        }
      }
    }
  };
  count_runs(image.height, image.width, true);
  count_runs(image.width, image.height, false);
  int mode = 0, best = 0;
  for (const auto& [len, n] : runs)
    if (n > best) best = n, mode = len;
  return mode;
}

// Room areas in pixels (components of one room class, counted on a grid of
// every k-th pixel, which is enough for areas of thousands of pixels): all
// rooms, and the bedrooms among them.
void RoomAreasPx(const Image8& image, std::vector<double>& rooms, std::vector<double>& bedrooms) {
  const int k = std::max(1, std::min(image.width, image.height) / 800);
  Grid<int32_t> coarse_key(GridSpec{0, 0, 1, (image.width + k - 1) / k, (image.height + k - 1) / k}, 0);
  for (int y = 0; y < coarse_key.height(); ++y) {
    for (int x = 0; x < coarse_key.width(); ++x) {
      const int v = int(image.at(x * k, y * k));
      if (v >= 3 && v <= 11 && v != 8) coarse_key.at(x, y) = v;
    }
  }
  int components = 0;
  const LabelGrid coarse = ComponentsByKey(coarse_key, &components);
  std::vector<double> size(size_t(components) + 1, 0);
  std::vector<int> klass(size_t(components) + 1, 0);
  for (size_t c = 0; c < coarse.size(); ++c) {
    if (coarse.data[c])
      size[size_t(coarse.data[c])] += double(k) * k, klass[size_t(coarse.data[c])] = coarse_key.data[c];
  }
  for (int id = 1; id <= components; ++id) {
    if (size[size_t(id)] < 2000) continue;  // specks and slivers of colour
    rooms.push_back(size[size_t(id)]);
    if (klass[size_t(id)] == 5) bedrooms.push_back(size[size_t(id)]);
  }
}

// The room-class raster resampled to cells (nearest pixel: cells are ~3 px),
// as walls (wall, railing) and regions of one room class, typed.
RasterPlan CubiCasaRasterPlan(const Image8& image, double m_per_px, const GridSpec& spec) {
  Grid<int32_t> key(spec, 0);
  Grid<uint8_t> wall(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const Vec2 c = spec.CellCenter(x, y);
      const int px = std::clamp(int(c.x() / m_per_px), 0, image.width - 1);
      const int py = std::clamp(image.height - 1 - int(c.y() / m_per_px), 0, image.height - 1);
      const int v = int(image.at(px, py));
      if (v == 2 || v == 8)
        wall.at(x, y) = 1;  // wall, railing
      else if (v >= 3 && v <= 11)
        key.at(x, y) = v;  // room classes (1 outdoor and 0 background stay outside)
    }
  }
  static const std::map<int, std::string> kTypes = {{3, "kitchen"},  {4, "living room"}, {5, "bedroom"},
                                                    {6, "bathroom"}, {7, "corridor"},    {9, "closet"},
                                                    {10, "garage"},  {11, "room"}};
  RasterPlan plan;
  plan.spec = spec;
  plan.wall = wall;
  int count = 0;
  plan.regions = ComponentsByKey(key, &count);
  for (size_t c = 0; c < key.size(); ++c) {
    const int id = plan.regions.data[c];
    if (id && !plan.types.count(id)) {
      const auto t = kTypes.find(key.data[c]);
      plan.types[id] = {t == kTypes.end() ? "room" : t->second};
      if (key.data[c] == 4) plan.types[id].push_back("dining room");  // CubiCasa merges living and dining
    }
  }
  return plan;
}

// The drawing of a CubiCasa plan: img_partition/<id>.png beside the
// annotation/ folder that holds the raster.
fs::path PartitionDrawingOf(const fs::path& raster) {
  return raster.parent_path().parent_path() / "img_partition" / raster.filename();
}

// Doors and windows from the plan's drawing when there is one and its walls
// agree with the raster's; a note says why not otherwise.
void AddPartitionOpenings(const fs::path& path, const Image8& classes, double m_per_px, const LabelGrid& rooms,
                          const ImportOptions& options, ImportedPlan& out) {
  const fs::path drawing_path = PartitionDrawingOf(path);
  out.layout.metadata["openings"] = "none";
  if (!fs::exists(drawing_path)) {
    out.notes.push_back(path.filename().string() + ": no drawing " + drawing_path.string() +
                        ", so no doors or windows");
    return;
  }
  const PartitionOpenings openings =
      ReadPartitionOpenings(ReadPngRgb8(drawing_path, 4'000'000), classes, m_per_px, rooms, options.openings);
  out.layout.metadata["partition_wall_agreement"] = openings.wall_agreement;
  if (openings.wall_agreement < options.min_wall_agreement) {
    out.notes.push_back(path.filename().string() + ": the walls of " + drawing_path.filename().string() +
                        " agree with the raster's on " + std::to_string(int(100 * openings.wall_agreement)) +
                        " % of their pixels, so its doors and windows are not used");
    return;
  }
  out.layout.metadata["openings"] = "img_partition";
  out.layout.metadata["unmatched_doors"] = openings.unmatched_doors;
  out.layout.doors.insert(out.layout.doors.end(), openings.doors.begin(), openings.doors.end());
  out.layout.windows = openings.windows;
}

}  // namespace

ImportedPlan ImportCubiCasa(const fs::path& path, const ImportOptions& options) {
  options.Check();
  const Image8 image = ReadPngIndices(path, 60'000'000);
  ImportedPlan out;
  out.name = path.stem().string();
  // Scale from the typical wall thickness.
  const int mode = TypicalWallRun(image);
  if (mode == 0) throw FileError(path.string(), "no wall pixels (class 2): not a CubiCasa room-class raster");
  const double wall_m_per_px = options.wall_thickness_m / mode;
  // The wall estimate fails where thick outer walls are the commonest run
  // (a third of the first 30 plans came out at half size or less, bedrooms
  // of 2 m²); room sizes vary less: scale so that the median bedroom (the
  // median room without one) has a typical area.
  std::vector<double> bedrooms, rooms;
  RoomAreasPx(image, rooms, bedrooms);
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  double m_per_px = wall_m_per_px;
  std::string method =
      "typical wall thickness (" + std::to_string(mode) + " px) = " + std::to_string(options.wall_thickness_m) + " m";
  if (!bedrooms.empty()) {
    m_per_px = std::sqrt(options.median_bedroom_m2 / median(bedrooms));
    method = "median bedroom (" + std::to_string(bedrooms.size()) + ") = " + std::to_string(options.median_bedroom_m2) +
             " m2";
  } else if (!rooms.empty()) {
    m_per_px = std::sqrt(options.median_room_m2 / median(rooms));
    method = "median room (" + std::to_string(rooms.size()) + ") = " + std::to_string(options.median_room_m2) + " m2";
  }
  GridSpec spec;
  spec.cell_m = options.cell_m;
  spec.origin_x = 0;
  spec.origin_y = 0;
  spec.width = int(std::ceil(image.width * m_per_px / spec.cell_m));
  spec.height = int(std::ceil(image.height * m_per_px / spec.cell_m));
  if (size_t(spec.width) * spec.height > (size_t(1) << 26))
    throw FileError(path.string(), "plan too large to rasterise");
  RasterPlanResult raster = LayoutFromRaster(CubiCasaRasterPlan(image, m_per_px, spec), options.raster);
  out.layout = std::move(raster.layout);
  out.layout.metadata = {{"source", "cubicasa"},
                         {"file", path.filename().string()},
                         {"scale_m_per_px", m_per_px},
                         {"scale_method", method},
                         {"scale_from_walls_m_per_px", wall_m_per_px},
                         {"dropped_small_regions", raster.dropped_small},
                         {"merged_enclosed_regions", raster.merged_enclosed},
                         {"split_around_regions", raster.split_around},
                         {"furnish", "rooms without objects"}};
  if (options.raster.open_boundaries) out.layout.metadata["open_boundaries"] = raster.open_boundaries;
  if (out.layout.rooms.empty()) throw FileError(path.string(), "no room regions found");
  if (options.partition_openings) AddPartitionOpenings(path, image, m_per_px, raster.rooms, options, out);
  return out;
}

ImportedPlan ImportIpa(const fs::path& path, const ImportOptions& options) {
  options.Check();
  std::string stem = path.stem().string();
  for (const std::string suffix : {"_gt_segmentation", "_furnitures", "_furniture"}) {
    if (stem.size() > suffix.size() && stem.substr(stem.size() - suffix.size()) == suffix) {
      stem = stem.substr(0, stem.size() - suffix.size());
    }
  }
  const fs::path dir = path.parent_path();
  const fs::path empty = dir / (stem + ".png"), gt = dir / (stem + "_gt_segmentation.png"),
                 furnished = dir / (stem + "_furnitures.png");
  for (const auto& p : {empty, gt}) {
    if (!fs::exists(p))
      throw FileError(p.string(), "missing: an ipa building needs <name>.png and <name>_gt_segmentation.png");
  }
  const Image8 map = ReadPngGray8(empty), truth = ReadPngGray8(gt);
  if (map.width != truth.width || map.height != truth.height) {
    throw FileError(gt.string(), "size differs from " + empty.filename().string());
  }
  const double m_per_px = 0.05;
  GridSpec spec;
  spec.cell_m = m_per_px;
  spec.width = map.width;
  spec.height = map.height;
  const auto at = [&](const Image8& img, int x, int y) { return img.at(x, img.height - 1 - y); };
  Grid<int32_t> key(spec, 0);
  Grid<uint8_t> wall(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (at(truth, x, y) > 250)
        key.at(x, y) = 1;
      else if (at(map, x, y) < 128)
        wall.at(x, y) = 1;
    }
  }
  RasterPlan plan;
  plan.spec = spec;
  plan.wall = wall;
  plan.regions = ComponentsByKey(key);
  ImportOptions o = options;
  RasterPlanResult raster = LayoutFromRaster(plan, o.raster);
  ImportedPlan out;
  out.name = stem;
  out.layout = std::move(raster.layout);
  // Furniture: occupied in the furnished map, free in the empty one; each
  // 8-connected blob becomes a low box (0.4 to 1.2 m by its size).
  int blobs = 0;
  if (fs::exists(furnished)) {
    const Image8 fmap = ReadPngGray8(furnished);
    if (fmap.width == map.width && fmap.height == map.height) {
      Grid<int32_t> fkey(spec, 0);
      for (int y = 0; y < spec.height; ++y) {
        for (int x = 0; x < spec.width; ++x) fkey.at(x, y) = at(fmap, x, y) < 128 && at(map, x, y) >= 128 ? 1 : 0;
      }
      int count = 0;
      const LabelGrid comps = ComponentsByKey(fkey, &count);
      std::vector<Box2> boxes(size_t(count) + 1, Box2{{1e300, 1e300}, {-1e300, -1e300}});
      std::vector<int> sizes(size_t(count) + 1, 0);
      for (int y = 0; y < spec.height; ++y) {
        for (int x = 0; x < spec.width; ++x) {
          const int id = comps.at(x, y);
          if (!id) continue;
          const Vec2 c = spec.CellCenter(x, y);
          boxes[size_t(id)].min = boxes[size_t(id)].min.cwiseMin(c);
          boxes[size_t(id)].max = boxes[size_t(id)].max.cwiseMax(c);
          ++sizes[size_t(id)];
        }
      }
      for (int id = 1; id <= count; ++id) {
        if (sizes[size_t(id)] < 4) continue;
        const Box2& b = boxes[size_t(id)];
        ObjectInfo obj;
        obj.room = RoomAt(raster.rooms, 0.5 * (b.min + b.max));
        if (obj.room == 0) continue;
        obj.id = ++blobs;
        obj.category = "cabinet";
        const double w = b.Width() + m_per_px, d = b.Height() + m_per_px;
        const double h = std::clamp(0.4 + 0.4 * std::sqrt(w * d), 0.4, 1.2);  // bigger blobs stand taller
        obj.center = {0.5 * (b.min.x() + b.max.x()), 0.5 * (b.min.y() + b.max.y()), 0.5 * h};
        obj.size = {w, d, h};
        out.layout.objects.push_back(obj);
      }
    }
  }
  out.layout.objects_given = true;
  out.layout.metadata = {{"source", "ipa"},
                         {"file", stem},
                         {"scale_m_per_px", m_per_px},
                         {"scale_method", "ipa maps are 0.05 m per pixel"},
                         {"furniture_blobs", blobs},
                         {"dropped_small_regions", raster.dropped_small},
                         {"merged_enclosed_regions", raster.merged_enclosed},
                         {"split_around_regions", raster.split_around},
                         {"furnish", "none"}};
  if (out.layout.rooms.empty()) throw FileError(gt.string(), "no rooms in the ground truth");
  return out;
}

ImportedPlan ImportPlan(PlanSource source, const fs::path& path, const ImportOptions& options) {
  switch (source) {
    case PlanSource::kR2V:
      return ImportR2V(path, options);
    case PlanSource::kCubiCasa:
      return ImportCubiCasa(path, options);
    case PlanSource::kIpa:
      return ImportIpa(path, options);
  }
  throw Error("import: unknown source");
}

std::vector<fs::path> PlanFiles(PlanSource source, const fs::path& folder) {
  std::vector<fs::path> files;
  fs::path dir = folder;
  if (source == PlanSource::kR2V && fs::is_directory(folder / "annotations")) dir = folder / "annotations";
  if (source == PlanSource::kCubiCasa && fs::is_directory(folder / "annotation")) dir = folder / "annotation";
  if (!fs::is_directory(dir)) throw FileError(folder.string(), "not a directory");
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const fs::path& p = entry.path();
    const std::string name = p.filename().string();
    if (source == PlanSource::kR2V && p.extension() == ".txt") files.push_back(p);
    if (source == PlanSource::kCubiCasa && p.extension() == ".png") files.push_back(p);
    if (source == PlanSource::kIpa && p.extension() == ".png" && name.find("_gt_segmentation") == std::string::npos &&
        name.find("_furniture") == std::string::npos &&
        fs::exists(p.parent_path() / (p.stem().string() + "_gt_segmentation.png"))) {
      files.push_back(p);
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace openplace
