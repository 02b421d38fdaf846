#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/cli/shipped_data.h"
#include "openplace/io/read.h"
#include "openplace/util/error.h"

namespace openplace::cli {
bool IsMapInput(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".yaml" || ext == ".yml" || ext == ".png" || ext == ".pgm";
}

PointCloud ReadCloudInWorldFrame(const std::filesystem::path& path, const SensorFrameOptions& frame_options,
                                 SensorFrame& frame) {
  PointCloud cloud = ReadPointCloud(path, ReadOptions{});
  frame = DetectSensorFrame(cloud, frame_options);
  LogSensorFrame(path.string(), cloud, frame);
  ApplySensorFrame(cloud, frame);
  return cloud;
}

void LogSensorFrame(const std::string& name, const PointCloud& cloud, const SensorFrame& frame) {
  // A conversion the user did not ask for changes every result: it is said
  // even with --quiet.
  const bool guessed = !frame.IsIdentity() && (frame.up_detected || frame.units_detected);
  Log(guessed || frame.up_uncertain ? LogLevel::kWarning : LogLevel::kInfo, name + ": " + frame.Describe());
  if (!cloud.offset.isZero()) {
    char text[160];
    std::snprintf(text, sizeof text, "(%.3f, %.3f, %.3f) m", cloud.offset.x(), cloud.offset.y(), cloud.offset.z());
    Log(LogLevel::kInfo, name + ": far from the origin; computed relative to " + text +
                             ", written back in the input's coordinates (offset_m)");
  }
}

void AddSensorFrameOptions(CLI::App& app, SensorFrameOptions& options) {
  app.add_option("--up", options.up, "Point clouds: the input axis that points up (auto, z, y, x, -z, -y, -x)")
      ->capture_default_str();
  app.add_option("--units", options.units, "Point clouds: the input's unit of length (auto, m, cm, mm)")
      ->capture_default_str();
}

void AddDetectorOptions(CLI::App& app, SegmentOptions& options) {
  app.add_option_function<std::string>(
         "--detector", [&options](const std::string& kind) { options.detector_kind = ParseDetectorKind(kind); },
         "Room detector: auto (fused on point clouds, geometric on 2D maps), geometric, learned (the region "
         "network, seeded watershed) or fused (the network's boundaries and extents with the geometric detector); "
         "docs/SEGMENTATION.md compares them")
      ->check(CLI::IsMember({"auto", "geometric", "learned", "fused"}))
      ->default_str(DetectorKindName(options.detector_kind));
  app.add_option("--region-model", options.region_model,
                 "learned/fused: the region network (.safetensors or its directory; default: the shipped "
                 "data/models/region_net)");
  app.add_option("--fused-boundary", options.learned.fused_boundary,
                 "fused: cells the network gives P(boundary) + P(door) at least this become walls")
      ->capture_default_str();
  app.add_flag_function(
      "--no-fused-extent", [&options](int64_t) { options.learned.fused_extent = false; },
      "fused: keep the geometric detector's room extents (do not grow rooms into what the network reads as inside)");
  app.add_flag_function(
      "--no-open-plan-split", [&options](int64_t) { options.open_plan.enabled = false; },
      "Labelled clouds: keep open-plan regions whole (by default a region whose labelled objects look like a "
      "kitchen on one side and a dining or living room on the other is split between them)");
  app.add_option("--open-plan-gain", options.open_plan.min_gain_nats,
                 "Labelled clouds: the log-likelihood gain (nats) an open-plan split must bring")
      ->capture_default_str();
}

int RunSegment(const SegmentCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  SegmentOptions seg_options = options.segment;
  UseShippedRegionNet(seg_options);
  UseCatalogueRoomContents(seg_options);
  ProgressPrinter progress(flags);
  seg_options.progress = progress.Callback();
  Segmentation seg;
  if (IsMapInput(options.input)) {
    Require(!options.rooms, "segment --rooms: " + options.input.string() +
                                " is a 2D map, which has no lintels to find doors at; give the point cloud");
    OccupancyMap map = ReadOccupancyMap(options.input, options.resolution_m);
    if (options.free_thresh) map.free_thresh = *options.free_thresh;
    if (options.occupied_thresh) map.occupied_thresh = *options.occupied_thresh;
    if (options.negate) map.negate = true;
    Require(map.free_thresh >= 0 && map.free_thresh < map.occupied_thresh && map.occupied_thresh <= 1,
            "segment: need 0 <= --free-thresh < --occupied-thresh <= 1");
    seg = SegmentOccupancyMap(map, seg_options);
  } else {
    const PointCloud cloud = ReadCloudInWorldFrame(options.input, options.frame, seg_options.input_frame);
    seg = options.rooms ? FindDoorsOfRooms(cloud, ReadLayout(*options.rooms), seg_options)
                        : SegmentPointCloud(cloud, seg_options);
  }
  progress.Finish();
  WriteSegmentation(options.out, seg);
  for (const std::string& note : seg.notes) {
    const bool warning = std::find(seg.warnings.begin(), seg.warnings.end(), note) != seg.warnings.end();
    Log(warning ? LogLevel::kWarning : LogLevel::kInfo, note);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.quiet) {
    out << "floors: " << seg.layout.floors.size() << ", rooms: " << seg.layout.rooms.size() << "\n";
    for (const FloorInfo& f : seg.layout.floors) {
      int rooms = 0;
      for (const RoomInfo& r : seg.layout.rooms) rooms += r.floor == f.index;
      out << "  floor " << f.index << ": z " << std::fixed << std::setprecision(2) << f.z_floor << " to " << f.z_ceiling
          << " m, " << rooms << " rooms, grid " << f.grid->width << " x " << f.grid->height << " at " << f.grid->cell_m
          << " m\n";
    }
    out << "wrote " << (options.out / "rooms.json").string() << " and pictures in " << std::setprecision(2) << seconds
        << " s\n";
    out.unsetf(std::ios::floatfield);
  }
  return 0;
}

Runner RegisterSegment(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<SegmentCommandOptions>();
  auto resolution = std::make_shared<double>(0);
  auto no_border = std::make_shared<bool>(false);
  app.add_option("INPUT", options->input, "Point cloud or mesh (.ply, .pcd, .xyz) or 2D map (.yaml, .png, .pgm)")
      ->required();
  app.add_option("--out", options->out, "Output directory")->required();
  // Defaults are the library's (SegmentOptions), shown in --help, never restated here.
  app.add_option("--cell-size", options->segment.maps.cell_m, "Grid cell size in metres (point clouds)")
      ->capture_default_str();
  app.add_option("--resolution", *resolution, "Metres per pixel of a PNG/PGM map without YAML");
  auto free_thresh = std::make_shared<double>(-1), occupied_thresh = std::make_shared<double>(-1);
  app.add_option(
      "--free-thresh", *free_thresh,
      "2D maps: free when (255 - v) / 255 is below this (map_server's free_thresh; default the YAML's or 0.196; "
      "0.02 = only v >= 250, the ipa_room_segmentation convention)");
  app.add_option("--occupied-thresh", *occupied_thresh, "2D maps: occupied above this (default the YAML's or 0.65)");
  app.add_flag("--negate", options->negate, "2D maps: white is occupied (map_server's negate)");
  AddSensorFrameOptions(app, options->frame);
  app.add_option("--threads", options->segment.threads, "Point clouds: floors segmented at once (0: one per core)")
      ->capture_default_str();
  app.add_option("--slices", options->segment.maps.slices, "Horizontal slices for the border map")
      ->capture_default_str();
  app.add_option("--occupancy-density", options->segment.maps.occupancy_points_per_m2,
                 "Points per m^2 of wall that the occupancy maps are thinned to (0: every point)")
      ->capture_default_str();
  app.add_option("--gamma", options->segment.maps.gamma, "Eq. 3 weight of the density map")->capture_default_str();
  app.add_option("--min-room-area", options->segment.detector.min_room_area_m2, "Smallest room, m^2")
      ->capture_default_str();
  app.add_option("--door-width", options->segment.detector.door_max_width_m, "Widest neck that separates two rooms, m")
      ->capture_default_str();
  app.add_option("--door-contrast", options->segment.detector.door_contrast_m,
                 "Point clouds: how much wider than a neck both sides must be for a door, m (half-widths)")
      ->capture_default_str();
  app.add_option("--map-door-contrast", options->segment.map_door_contrast_m, "The same for 2D maps, m")
      ->capture_default_str();
  app.add_option("--min-floor-seen", options->segment.detector.min_floor_seen_share,
                 "Point clouds: drop regions with floor points in fewer than this share of their cells (wall hollows)")
      ->capture_default_str();
  app.add_option("--wall-gap", options->segment.detector.wall_gap_max_m,
                 "Point clouds: close gaps up to this wide in wall lines, m; 0 = off (measured mixed on scans: "
                 "docs/SEGMENTATION.md)")
      ->capture_default_str();
  app.add_option("--map-wall-gap", options->segment.map_wall_gap_m,
                 "2D maps: close gaps up to this wide in drawn wall lines (doors, cubicle openings), m; 0 = off")
      ->capture_default_str();
  app.add_flag("--no-border", *no_border, "Ablation: ignore the border map (density only)");
  auto rooms = std::make_shared<std::string>();
  app.add_option("--rooms", *rooms,
                 "Point clouds: keep these rooms (rooms.json or truth.json) and only find their doors in the scan "
                 "(replacing the doors the file lists)")
      ->check(CLI::ExistingFile);
  AddDetectorOptions(app, options->segment);
  return [options, resolution, no_border, free_thresh, occupied_thresh, rooms, &flags]() {
    SegmentCommandOptions o = *options;
    if (!rooms->empty()) o.rooms = *rooms;
    if (*resolution > 0) o.resolution_m = *resolution;
    if (*free_thresh >= 0) o.free_thresh = *free_thresh;
    if (*occupied_thresh >= 0) o.occupied_thresh = *occupied_thresh;
    if (*no_border) o.segment.detector.use_border = false;
    return RunSegment(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
