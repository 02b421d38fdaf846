#include <chrono>
#include <iomanip>
#include <iostream>

#include "openplace/cli/commands.h"
#include "openplace/cli/shipped_data.h"
#include "openplace/io/occupancy_map.h"
#include "openplace/io/read.h"
#include "openplace/util/error.h"

namespace openplace::cli {

namespace {

// The fusion weights of the shipped calibration for this kind of map, when
// it was made with the same shape prior (else equal weights, no bias).
TypeFusion ShippedFusion(const std::string& name, const RoomShapePrior* prior) {
  const auto path = ShippedCalibration(name);
  if (!path || prior == nullptr) return {};
  try {
    const Calibration calibration = ReadCalibration(*path);
    if (calibration.shape_prior == prior->identity() && calibration.fusion_types == prior->types()) {
      return calibration.scoring.fusion;
    }
  } catch (const Error& e) {
    Log(LogLevel::kWarning, e.what());
  }
  return {};
}

}  // namespace

BuildingMap BuildFromInput(const BuildCommandOptions& options, std::optional<PointCloud> cloud,
                           const ProgressCallback& progress) {
  const std::unique_ptr<Encoder> encoder = MakeEncoder(ResolveModel(options.encoder));
  std::optional<BuildingLayout> rooms;
  if (options.rooms) rooms = ReadLayout(*options.rooms);
  std::optional<RoomShapePrior> prior;
  if (!options.no_shape_prior) {
    const auto path = options.shape_prior ? options.shape_prior : ShippedShapePrior();
    if (path) {
      prior = RoomShapePrior::Load(*path);
    } else {
      Log(LogLevel::kWarning,
          "no room-shape prior found (data/priors/room_shape.json): rooms are typed from their views alone");
    }
  }
  BuildOptions build = options.build;
  UseShippedRegionNet(build.segment);
  UseCatalogueRoomContents(build.segment);
  const bool map_input = !cloud && IsMapInput(options.input);
  const std::string input_name = cloud ? std::string("the given cloud") : options.input.string();
  OccupancyMap occupancy;
  if (map_input) {
    occupancy = ReadOccupancyMap(options.input, options.resolution_m);
    if (options.free_thresh) occupancy.free_thresh = *options.free_thresh;
  } else {
    SensorFrame frame;
    if (cloud) {
      frame = DetectSensorFrame(*cloud, options.frame);
      LogSensorFrame(input_name, *cloud, frame);
      ApplySensorFrame(*cloud, frame);
    } else {
      cloud = ReadCloudInWorldFrame(options.input, options.frame, frame);
    }
    build.segment.input_frame = frame;
    if (options.ignore_labels) cloud->labels.clear();
  }
  // One line before the work starts when the rooms will be typed from their shape alone.
  const bool shape_only = map_input || (encoder->NeedsLabels() && !cloud->has_labels());
  if (shape_only && encoder->NeedsLabels()) {
    Log(LogLevel::kWarning,
        input_name + (map_input ? " is a 2D map" : " has no per-point labels") + ": the " + encoder->Name() +
            " encoder types its rooms from their shape alone; for what the "
            "rooms look like, run `openplace model fetch openai/clip-vit-base-patch16`, then build with "
            "`--encoder clip --model openai/clip-vit-base-patch16`");
  } else if (map_input) {
    Log(LogLevel::kWarning, input_name + " is a 2D map: its rooms are typed from their shape alone");
  }
  build.progress = progress;
  build.source = cloud && options.input.empty() ? "cloud" : options.input.string();
  build.shape_prior = prior ? &*prior : nullptr;
  build.fusion = ShippedFusion(encoder->Name() + (shape_only ? "-shape" : ""), build.shape_prior);
  if (options.out.empty()) build.write_snapshots = false;
  if (map_input) {
    BuildingLayout layout;
    std::vector<FloorSegmentation> segmented_floors;
    if (rooms) {
      layout = *rooms;
    } else {
      SegmentOptions seg = build.segment;
      seg.progress = build.progress;
      Segmentation segmentation = SegmentOccupancyMap(occupancy, seg);
      layout = std::move(segmentation.layout);
      segmented_floors = std::move(segmentation.floors);
    }
    if (options.out.empty()) return BuildMapWithoutViews(layout, *encoder, build);
    return BuildMapDirectoryWithoutViews(layout, *encoder, build, options.out, std::move(segmented_floors));
  }
  if (options.out.empty()) return BuildMap(*cloud, rooms, *encoder, build);
  return BuildMapDirectory(*cloud, rooms, *encoder, build, options.out);
}

int RunBuild(const BuildCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const QuietInfoLogs hide_information(flags.quiet);
  const auto start = std::chrono::steady_clock::now();
  ProgressPrinter progress(flags);
  const BuildingMap map = BuildFromInput(options, std::nullopt, progress.Callback());
  progress.Finish();
  for (const auto& note : map.notes) {
    if (note.find("no per-point labels") == std::string::npos &&
        note.find("a 2D map has no views") == std::string::npos) {
      const bool warning = std::find(map.warnings.begin(), map.warnings.end(), note) != map.warnings.end();
      Log(warning ? LogLevel::kWarning : LogLevel::kInfo, note);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.quiet) {
    out << "map of " << map.layout.rooms.size() << " rooms on " << map.layout.floors.size() << " floors, encoder "
        << map.encoder.identity << ", rooms typed from " << map.Typing() << "\n";
    for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
      const RoomInfo& r = map.layout.rooms[i];
      const MapRoom& m = map.rooms[i];
      double p = 0;
      for (const double v : m.type_probabilities) p = std::max(p, v);
      out << "  room " << std::setw(3) << r.id << "  floor " << r.floor << "  " << std::left << std::setw(13)
          << (r.type.empty() ? "(unknown)" : r.type) << std::right << std::fixed << std::setprecision(2) << " p " << p
          << "  area " << std::setw(6) << Area(r.polygon) << " m2  views " << m.embedding.informative_views << "/"
          << m.embedding.views << "\n";
      out.unsetf(std::ios::floatfield);
    }
    out << "wrote " << (options.out / "map.json").string() << " in " << std::fixed << std::setprecision(2) << seconds
        << " s\n";
    out.unsetf(std::ios::floatfield);
  }
  return 0;
}

Runner RegisterBuild(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<BuildCommandOptions>();
  auto aggregation = std::make_shared<std::string>(AggregationName(options->build.aggregation));
  auto no_snapshots = std::make_shared<bool>(false);
  auto rooms = std::make_shared<std::string>();
  app.add_option("INPUT", options->input,
                 "Point cloud or mesh (.ply, .pcd, .xyz; labels let the lexical encoder read views), or a 2D map "
                 "(.yaml, .png, .pgm)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", options->out, "Map directory to write (replaced atomically)")->required();
  app.add_option("--encoder", options->encoder.name, "Encoder: lexical (WordNet, no weights)")->capture_default_str();
  app.add_option("--model", options->encoder.model, "Model directory for weight-based encoders");
  app.add_option("--wordnet", options->encoder.wordnet_dir,
                 "WordNet 3.0 database directory (default /usr/share/wordnet)");
  app.add_option("--rooms", *rooms, "Use these rooms (rooms.json or truth.json) instead of segmenting")
      ->check(CLI::ExistingFile);
  app.add_option("--views", options->build.snap.cameras.views, "Snapshots per room")->capture_default_str();
  app.add_option("--k", options->build.kmeans.k, "Representative views per room (k-means)")->capture_default_str();
  app.add_option("--aggregation", *aggregation, "Room-to-text similarity over representatives: max or mean")
      ->capture_default_str();
  app.add_option("--cell-size", options->build.segment.maps.cell_m, "Segmentation grid cell, m")->capture_default_str();
  app.add_flag("--no-snapshots", *no_snapshots, "Do not keep the snapshot PNGs");
  auto prior = std::make_shared<std::string>();
  auto resolution = std::make_shared<double>(0);
  auto free_thresh = std::make_shared<double>(-1);
  app.add_option("--shape-prior", *prior, "Room-shape prior (default: the shipped data/priors/room_shape.json)")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-shape-prior", options->no_shape_prior, "Type rooms from their views alone");
  app.add_flag("--ignore-labels", options->ignore_labels, "Build as from an unlabelled scan (rooms typed by shape)");
  app.add_option("--resolution", *resolution, "2D maps without YAML: metres per pixel");
  AddSensorFrameOptions(app, options->frame);
  AddDetectorOptions(app, options->build.segment);
  app.add_option("--free-thresh", *free_thresh,
                 "2D maps: free when (255 - v) / 255 < this (default: the YAML's or 0.196)");
  return [options, aggregation, no_snapshots, rooms, prior, resolution, free_thresh, &flags]() {
    BuildCommandOptions o = *options;
    if (!prior->empty()) o.shape_prior = *prior;
    if (*resolution > 0) o.resolution_m = *resolution;
    if (*free_thresh >= 0) o.free_thresh = *free_thresh;
    o.build.aggregation = ParseAggregation(*aggregation);
    o.build.write_snapshots = !*no_snapshots;
    if (!rooms->empty()) o.rooms = *rooms;
    return RunBuild(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
