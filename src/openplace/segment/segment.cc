#include "openplace/segment/segment.h"

#include "openplace/segment/doors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>

#include "openplace/io/png.h"
#include "openplace/segment/overlay.h"
#include "openplace/segment/polygonize.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"
#include "openplace/util/memory.h"
#include "openplace/util/parallel.h"
#include "openplace/util/version.h"

namespace openplace {

namespace {
constexpr EnumName<DetectorKind> kDetectorKindNames[] = {{DetectorKind::kAuto, "auto"},
                                                         {DetectorKind::kGeometric, "geometric"},
                                                         {DetectorKind::kLearned, "learned"},
                                                         {DetectorKind::kFused, "fused"}};
}  // namespace

DetectorKind ParseDetectorKind(const std::string& name) {
  return ParseEnumName<DetectorKind>(kDetectorKindNames, name, "detector");
}

std::string DetectorKindName(DetectorKind kind) {
  return std::string(NameOfEnum<DetectorKind>(kDetectorKindNames, kind));
}

void SegmentOptions::Check() const {
  maps.Check();
  floors.Check();
  detector.Check();
  learned.Check();
  open_plan.Check();
  doors.Check();
  Require(polygon_tolerance_m >= 0 && polygon_tolerance_m < 1, "polygon tolerance must be in [0, 1) m");
  Require(map_door_contrast_m >= 0, "map door contrast must be non-negative");
  Require(map_wall_gap_m >= 0 && map_wall_gap_m <= 5, "map wall gap must be in [0, 5] m");
  Require(threads >= 0, "the thread count must be >= 0 (0: one per core)");
}

namespace {

// The detector options.detector_kind names, with `geometric` as its
// geometric options.
std::unique_ptr<RegionDetector> MakeDetector(const SegmentOptions& options, const GeometricDetectorOptions& geometric,
                                             bool two_d_map, std::vector<std::string>& warnings) {
  DetectorKind kind = options.detector_kind;
  std::filesystem::path model = options.region_model;
  if (kind == DetectorKind::kAuto) {
    kind = two_d_map ? DetectorKind::kGeometric : DetectorKind::kFused;
    if (kind == DetectorKind::kFused && model.empty()) {
      warnings.push_back(
          "no region network (data/models/region_net) is installed or given (region_model): rooms come from the "
          "geometric detector alone, which is less exact on scans (docs/SEGMENTATION.md)");
      kind = DetectorKind::kGeometric;
    }
  }
  if (kind == DetectorKind::kGeometric) return std::make_unique<GeometricRegionDetector>(geometric);
  if (model.empty()) {
    throw Error(std::string("the ") + DetectorKindName(kind) +
                " detector needs a region network (region_model): data/models/region_net/model.safetensors is not "
                "installed");
  }
  auto net = std::make_shared<const RegionNet>(RegionNet::Load(model));
  if (kind == DetectorKind::kLearned) return std::make_unique<LearnedRegionDetector>(std::move(net), options.learned);
  return std::make_unique<FusedRegionDetector>(std::move(net), geometric, options.learned);
}

std::string ShortNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Turns a floor's region labels into rooms with global ids.
void AddFloorRooms(Segmentation& seg, FloorSegmentation& floor, const DetectedRegions& regions, int floor_index,
                   const SegmentOptions& options, int& next_id) {
  const int count = static_cast<int>(regions.scores.size());
  std::vector<int> global(count + 1, 0);
  std::vector<Polygon2> polygons = TraceRegions(regions.labels, count, options.polygon_tolerance_m);
  for (int r = 1; r <= count; ++r) {
    Polygon2 polygon = std::move(polygons[static_cast<size_t>(r - 1)]);
    if (polygon.size() < 3) continue;
    RoomInfo room;
    room.id = next_id++;
    room.floor = floor_index;
    room.type = "room";
    room.polygon = std::move(polygon);
    room.score = regions.scores[r - 1];
    global[r] = room.id;
    seg.layout.rooms.push_back(std::move(room));
  }
  floor.rooms = LabelGrid(regions.labels.spec, 0);
  for (size_t c = 0; c < floor.rooms.size(); ++c) floor.rooms.data[c] = global[regions.labels.data[c]];
  for (const std::string& note : regions.notes) seg.notes.push_back(note);
}

// The doors and open connections of one floor's rooms, from its maps: the
// same for segmented rooms and rooms given, so that the shape prior reads
// the same openings at training and at run time.
void AddOpenings(const FloorMaps& maps, const LabelGrid& rooms, int floor, const DoorDetectionOptions& options,
                 std::vector<DoorInfo>& out) {
  for (const DoorInfo& door :
       DetectDoors(maps.lintel, maps.border, rooms, maps.footprint, maps.floor_seen, floor, options))
    out.push_back(door);
  for (const DoorInfo& open : DetectOpenConnections(maps.border, maps.lintel, rooms, maps.floor_seen, floor, options))
    out.push_back(open);
}

FloorInfo FloorWithGrid(int index, double z_floor, double z_ceiling, const GridSpec& spec) {
  FloorInfo f;
  f.index = index;
  f.z_floor = z_floor;
  f.z_ceiling = z_ceiling;
  FloorGrid g;
  g.origin_x = spec.origin_x;
  g.origin_y = spec.origin_y;
  g.cell_m = spec.cell_m;
  g.width = spec.width;
  g.height = spec.height;
  g.label_image = "floor" + std::to_string(index) + "_rooms.png";
  f.grid = g;
  return f;
}

}  // namespace

namespace {

// What one floor of a point cloud gives, before its rooms get global ids.
struct FloorResult {
  FloorSegmentation floor;
  DetectedRegions regions;
  nlohmann::json maps_json;        // rooms.json's metadata.floor_maps entry
  std::vector<std::string> notes;  // in the order they arose
  std::vector<std::string> warnings;
};

FloorResult SegmentFloor(const PointCloud& cloud, const PointCloud& input, const FloorBand& band,
                         const SegmentOptions& options, const RegionDetector& detector,
                         const std::vector<uint32_t>& open_plan_points) {
  FloorResult out;
  FloorSegmentation& floor = out.floor;
  floor.maps = ComputeFloorMaps(cloud, band, options.maps);
  if (floor.maps.slices_kept == 0) {
    out.warnings.push_back("floor " + std::to_string(band.index) +
                           ": no slice has any occupied cell; the border map is empty");
  } else if (floor.maps.slices_nearest_kept > 0) {
    // A note, not a warning: uniform samplings of thick walls (both faces)
    // land here on every floor and segment as well as scanner scans.
    out.notes.push_back("floor " + std::to_string(band.index) + ": no slice has a wall-like occupied area (between 1/" +
                        ShortNumber(options.maps.delta_b) + " and 1/" + ShortNumber(options.maps.delta_t) +
                        " of the floor's); the border map uses the " + std::to_string(floor.maps.slices_nearest_kept) +
                        " slices nearest to that range");
  }
  out.regions = detector.Detect(floor.maps);
  floor.free_space = std::move(out.regions.free_space);
  // What Eq. 1 saw, for whoever checks a segmentation.
  const auto round3 = [](double v) { return std::round(v * 1000) / 1000; };
  nlohmann::json areas = nlohmann::json::array();
  for (double a : floor.maps.slice_area_m2) areas.push_back(round3(a));
  out.maps_json = {{"floor", band.index},
                   {"footprint_area_m2", round3(floor.maps.footprint_area_m2)},
                   {"slice_area_m2", areas},
                   {"slice_kept", floor.maps.slice_kept},
                   {"slices_nearest_kept", floor.maps.slices_nearest_kept},
                   {"wall_points_per_m2", std::round(floor.maps.wall_points_per_m2)},
                   {"occupancy_keep", round3(floor.maps.occupancy_keep)}};
  for (const OpenPlanSplit& split : SplitOpenPlanRegions(cloud.positions, input, band, options.room_contents,
                                                         options.open_plan, out.regions, &open_plan_points)) {
    out.notes.push_back("floor " + std::to_string(band.index) + ": an open-plan region split along " +
                        (split.axis == 0 ? "x = " : "y = ") + ShortNumber(std::round(split.line_m * 100) / 100) +
                        " m into a " + split.type_a + " part and a " + split.type_b + " part (what its " +
                        std::to_string(split.objects_a + split.objects_b) + " labelled objects look like)");
  }
  return out;
}

// SegmentFloor of every band, in band order. Floors run concurrently, on up
// to options.threads threads: each reads the whole cloud (its maps pick
// their band's points) and they share nothing else. On two cores this took
// the two floors of a 10M-point scan from 0.45 to 0.24 s. The progress
// callback is only called from the calling thread.
std::vector<FloorResult> SegmentFloors(const PointCloud& cloud, const PointCloud& input, const FloorSplit& split,
                                       const SegmentOptions& options, const RegionDetector& detector,
                                       const std::vector<uint32_t>& open_plan_points) {
  const size_t count = split.floors.size();
  const size_t threads =
      std::min<size_t>(count, static_cast<size_t>(options.threads > 0 ? options.threads : DefaultThreadCount()));
  std::optional<SingleThreadedBlas> one_blas_thread;  // outlives the threads
  if (threads > 1) one_blas_thread.emplace();
  std::vector<std::future<FloorResult>> pending(count);
  std::vector<FloorResult> results;
  size_t started = 0;
  const auto start = [&](size_t f) {
    pending[f] = std::async(threads > 1 ? std::launch::async : std::launch::deferred, SegmentFloor, std::cref(cloud),
                            std::cref(input), std::cref(split.floors[f]), std::cref(options), std::cref(detector),
                            std::cref(open_plan_points));
  };
  for (; started < threads; ++started) start(started);
  for (size_t f = 0; f < count; ++f) {
    ReportProgress(options.progress, "segmenting floors", static_cast<double>(f) / count);
    // get() rethrows a floor's error; the other floors' threads are joined
    // by their futures' destructors.
    results.push_back(pending[f].get());
    if (started < count) start(started++);
  }
  return results;
}

}  // namespace

std::optional<std::vector<DoorInfo>> DetectDoorsOfRooms(const PointCloud& cloud, const BuildingLayout& rooms,
                                                        const SegmentOptions& options) {
  options.Check();
  std::vector<DoorInfo> doors;
  const FloorSplit split = SplitFloors(cloud, options.floors);
  if (split.tilt_deg > 0) return std::nullopt;
  for (const FloorBand& band : split.floors) {
    const FloorMaps maps = ComputeFloorMaps(cloud, band, options.maps);
    LabelGrid grid(maps.spec, 0);
    for (const RoomInfo& room : rooms.rooms)
      if (room.floor == band.index) RasterizePolygon(room.polygon, room.id, grid);
    AddOpenings(maps, grid, band.index, options.doors, doors);
  }
  return doors;
}

bool ReplaceDoorsOfRooms(const PointCloud& cloud, BuildingLayout& rooms, const SegmentOptions& options) {
  rooms.doors.clear();
  rooms.metadata.erase("openings");
  auto doors = DetectDoorsOfRooms(cloud, rooms, options);
  if (!doors) return false;
  rooms.doors.insert(rooms.doors.end(), doors->begin(), doors->end());
  rooms.metadata["openings"] = "lintels";
  return true;
}

Segmentation FindDoorsOfRooms(const PointCloud& cloud, BuildingLayout rooms, const SegmentOptions& options) {
  Segmentation seg;
  seg.offset_m = cloud.offset;
  TranslateLayout(rooms, -cloud.offset);
  if (ReplaceDoorsOfRooms(cloud, rooms, options)) {
    const auto found = std::count_if(rooms.doors.begin(), rooms.doors.end(), [](const DoorInfo& d) { return !d.open; });
    seg.notes.push_back("found " + std::to_string(found) + " doors and " +
                        std::to_string(rooms.doors.size() - size_t(found)) + " open connections of the " +
                        std::to_string(rooms.rooms.size()) + " rooms given");
  } else {
    seg.warnings.push_back("the scan is tilted: its doors were not looked for, and the rooms are written without any");
    seg.notes.push_back(seg.warnings.back());
  }
  seg.layout = std::move(rooms);
  return seg;
}

Segmentation SegmentPointCloud(const PointCloud& input, const SegmentOptions& options, const RegionDetector* detector) {
  options.Check();
  if (input.empty()) throw Error("the point cloud is empty: nothing to segment");
  Segmentation seg;
  std::unique_ptr<RegionDetector> fallback;
  if (detector == nullptr) detector = (fallback = MakeDetector(options, options.detector, false, seg.warnings)).get();
  seg.offset_m = input.offset;
  ReportProgress(options.progress, "finding floors", 0.0);
  seg.split = SplitFloors(input, options.floors);
  seg.notes = seg.split.notes;
  const PointCloud* cloud = &input;
  PointCloud leveled;
  if (seg.split.tilt_deg > 0) {
    leveled.positions = input.positions;
    ApplyRotation(leveled, seg.split.leveled_from_input);
    cloud = &leveled;
  }
  int next_id = 1;
  const std::vector<uint32_t> open_plan_points = OpenPlanCandidates(input, options.room_contents, options.open_plan);
  std::vector<FloorResult> floors = SegmentFloors(*cloud, input, seg.split, options, *detector, open_plan_points);
  nlohmann::json floor_maps = nlohmann::json::array();
  for (size_t f = 0; f < floors.size(); ++f) {
    FloorResult& result = floors[f];
    const FloorBand& band = seg.split.floors[f];
    seg.warnings.insert(seg.warnings.end(), result.warnings.begin(), result.warnings.end());
    seg.notes.insert(seg.notes.end(), result.notes.begin(), result.notes.end());
    seg.layout.floors.push_back(FloorWithGrid(band.index, band.z_floor, band.z_ceiling, result.floor.maps.spec));
    floor_maps.push_back(std::move(result.maps_json));
    AddFloorRooms(seg, result.floor, result.regions, band.index, options, next_id);
    const FloorSegmentation& done = result.floor;
    AddOpenings(done.maps, done.rooms, band.index, options.doors, seg.layout.doors);
    seg.floors.push_back(std::move(result.floor));
  }
  seg.layout.metadata["openings"] = "lintels";
  ReportProgress(options.progress, "segmenting floors", 1.0);
  seg.notes.insert(seg.notes.end(), seg.warnings.begin(), seg.warnings.end());
  seg.layout.metadata["generator"] = std::string("openplace segment ") + kVersion;
  seg.layout.metadata["detector"] = detector->Name();
  seg.layout.metadata["tilt_deg"] = std::round(seg.split.tilt_deg * 100) / 100;
  seg.layout.metadata["floor_maps"] = std::move(floor_maps);
  seg.layout.metadata["input_frame"] = SensorFrameJson(options.input_frame);
  if (seg.layout.rooms.empty()) seg.notes.push_back("no room found");
  seg.layout.metadata["notes"] = seg.notes;
  return seg;
}

FloorMaps OccupancyFloorMaps(const OccupancyMap& map) {
  FloorMaps maps;
  GridSpec& spec = maps.spec;
  spec.origin_x = map.origin_x;
  spec.origin_y = map.origin_y;
  spec.cell_m = map.resolution_m;
  spec.width = map.image.width;
  spec.height = map.image.height;
  maps.density = Grid<float>(spec, 0.0f);
  maps.border = Grid<uint8_t>(spec, 0);
  maps.combined = Grid<float>(spec, 0.0f);
  maps.floor_seen = Grid<uint8_t>(spec, 0);
  maps.unknown = Grid<uint8_t>(spec, 0);
  size_t free_cells = 0;
  for (int row = 0; row < map.image.height; ++row) {
    const int y = spec.height - 1 - row;
    for (int x = 0; x < spec.width; ++x) {
      const auto cell = map.Classify(map.image.at(x, row));
      // Unknown pixels inside a building are obstacles too (furniture drawn in grey).
      const bool occupied = cell != OccupancyMap::Cell::kFree;
      maps.density.at(x, y) = occupied ? 1.0f : 0.0f;
      maps.border.at(x, y) = occupied;
      maps.combined.at(x, y) = occupied ? 1.0f : 0.0f;
      maps.floor_seen.at(x, y) = cell == OccupancyMap::Cell::kFree;
      maps.unknown.at(x, y) = cell != OccupancyMap::Cell::kFree && cell != OccupancyMap::Cell::kOccupied;
      free_cells += cell == OccupancyMap::Cell::kFree;
    }
  }
  // Rooms may cover free space and the obstacles it encloses (furniture);
  // walls connect to the outside and stay out.
  maps.footprint = FillHoles(maps.floor_seen);
  maps.footprint_area_m2 = static_cast<double>(free_cells) * spec.CellArea();
  maps.slices_kept = 1;
  return maps;
}

Segmentation SegmentOccupancyMap(const OccupancyMap& map, const SegmentOptions& options,
                                 const RegionDetector* detector) {
  options.Check();
  Require(map.image.width > 0 && map.image.height > 0, "the map image is empty");
  Require(static_cast<int64_t>(map.image.width) <= options.maps.max_cells_per_side &&
              static_cast<int64_t>(map.image.height) <= options.maps.max_cells_per_side,
          "the map is larger than " + std::to_string(options.maps.max_cells_per_side) + " pixels per side");
  // The floor's maps and the detector's grids: about 24 bytes per pixel.
  CheckMemoryBudget(
      static_cast<uint64_t>(map.image.width) * map.image.height * 24,
      "segmenting the " + std::to_string(map.image.width) + " x " + std::to_string(map.image.height) + " pixel map");
  GeometricDetectorOptions detector_options = options.detector;
  detector_options.grow_into_walls = false;  // rooms of a 2D map are its free space
  detector_options.wall_closing_m = 0;       // map walls are solid already
  detector_options.door_contrast_m = options.map_door_contrast_m;
  detector_options.wall_gap_max_m = options.map_wall_gap_m;
  Segmentation seg;
  std::unique_ptr<RegionDetector> fallback;
  if (detector == nullptr) detector = (fallback = MakeDetector(options, detector_options, true, seg.warnings)).get();
  seg.from_2d_map = true;
  FloorSegmentation floor;
  floor.maps = OccupancyFloorMaps(map);
  if (floor.maps.footprint_area_m2 <= 0) {
    seg.notes.push_back("the map has no free space: no room found");
  }
  DetectedRegions regions = detector->Detect(floor.maps);
  floor.free_space = std::move(regions.free_space);
  seg.layout.floors.push_back(FloorWithGrid(0, 0.0, 2.5, floor.maps.spec));
  int next_id = 1;
  AddFloorRooms(seg, floor, regions, 0, options, next_id);
  seg.floors.push_back(std::move(floor));
  seg.layout.metadata["generator"] = std::string("openplace segment ") + kVersion;
  seg.layout.metadata["detector"] = detector->Name();
  seg.layout.metadata["source_map"] = map.image_path.string();
  if (seg.layout.rooms.empty() && seg.notes.empty()) seg.notes.push_back("no room found");
  seg.layout.metadata["notes"] = seg.notes;
  return seg;
}

Image16 LabelsToImage(const LabelGrid& labels) {
  Image16 image(labels.width(), labels.height(), 1);
  for (int y = 0; y < labels.height(); ++y)
    for (int x = 0; x < labels.width(); ++x)
      image.at(x, labels.height() - 1 - y) = static_cast<uint16_t>(std::clamp(labels.at(x, y), 0, 65535));
  return image;
}

Image8 OccupancyImage(const FloorSegmentation& floor) {
  const auto& free = floor.free_space;
  const auto& footprint = floor.maps.footprint;
  const auto& unknown = floor.maps.unknown;
  Image8 image(free.width(), free.height(), 1, 205);
  for (int y = 0; y < free.height(); ++y) {
    for (int x = 0; x < free.width(); ++x) {
      uint8_t v = 205;
      const bool known = unknown.size() == free.size() ? unknown.at(x, y) == 0 : true;
      if (free.at(x, y)) {
        v = 254;
      } else if (known && (footprint.size() != free.size() || footprint.at(x, y))) {
        v = 0;
      }
      image.at(x, free.height() - 1 - y) = v;
    }
  }
  return image;
}

LabelGrid ImageToLabels(const Image16& image, const GridSpec& spec) {
  Require(image.width == spec.width && image.height == spec.height, "label image size does not match its grid");
  LabelGrid labels(spec, 0);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) labels.at(x, y) = image.at(x, spec.height - 1 - y);
  return labels;
}

namespace {

Image8 GreyImage(const GridSpec& spec, const std::function<double(size_t)>& value) {
  Image8 image(spec.width, spec.height, 1);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
      const double v = std::clamp(value(static_cast<size_t>(y) * spec.width + x), 0.0, 1.0);
      image.at(x, spec.height - 1 - y) = static_cast<uint8_t>(std::lround(255 * (1 - v)));  // dark = high
    }
  return image;
}

}  // namespace

void WriteFloorPictures(const std::filesystem::path& dir, const FloorSegmentation& floor, bool from_2d_map,
                        const std::map<int, std::string>& labels) {
  const GridSpec& spec = floor.maps.spec;
  const std::string stem = "floor" + std::to_string(floor.maps.floor_index);
  const auto file = [&](const char* suffix) { return dir / (stem + suffix); };
  WritePng(file("_rooms.png"), LabelsToImage(floor.rooms));
  // A 2D map's density, border and combined maps are all its occupancy:
  // only the one the detector reads is written.
  if (!from_2d_map) {
    WritePng(file("_density.png"), GreyImage(spec, [&](size_t c) { return floor.maps.density.data[c]; }));
    WritePng(file("_border.png"), GreyImage(spec, [&](size_t c) { return floor.maps.border.data[c]; }));
  }
  WritePng(file("_combined.png"), GreyImage(spec, [&](size_t c) { return floor.maps.combined.data[c]; }));
  if (floor.free_space.size() == spec.size()) {
    WritePng(file("_free.png"), GreyImage(spec, [&](size_t c) { return floor.free_space.data[c] ? 0.0 : 1.0; }));
  }
  WritePng(file("_overlay.png"), FloorOverlay(floor, labels));
}

Image8 FloorOverlay(const FloorSegmentation& floor, const std::map<int, std::string>& labels) {
  OverlayInput overlay;
  overlay.maps = &floor.maps;
  overlay.rooms = &floor.rooms;
  overlay.labels = labels;
  overlay.title = "floor " + std::to_string(floor.maps.floor_index);
  return RenderOverlay(overlay);
}

void WriteSegmentation(const std::filesystem::path& dir, const Segmentation& seg) {
  ReplaceDirectory(dir, "rooms.json", [&](const std::filesystem::path& temp) {
    // Floors' pictures are independent: one floor per core (PNG encoding is
    // most of the time of writing).
    ParallelFor(seg.floors.size(), 0, [&](size_t f) {
      const FloorSegmentation& floor = seg.floors[f];
      WriteFloorPictures(temp, floor, seg.from_2d_map, RoomLabels(seg.layout, floor.maps.floor_index));
    });
    BuildingLayout in_input = seg.layout;
    TranslateLayout(in_input, seg.offset_m);
    if (!seg.offset_m.isZero()) in_input.metadata["offset_m"] = {seg.offset_m.x(), seg.offset_m.y(), seg.offset_m.z()};
    WriteLayout(temp / "rooms.json", in_input);
  });
}

}  // namespace openplace
