#include <chrono>
#include <iomanip>
#include <iostream>

#include "openplace/cli/commands.h"
#include "openplace/io/read.h"
#include "openplace/util/error.h"

namespace openplace::cli {

int RunBuild(const BuildCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  const std::unique_ptr<Encoder> encoder = MakeEncoder(ResolveModel(options.encoder));
  std::optional<BuildingLayout> rooms;
  if (options.rooms) rooms = ReadLayout(*options.rooms);
  const PointCloud cloud = ReadPointCloud(options.input, ReadOptions{});
  ProgressPrinter progress(flags);
  BuildOptions build = options.build;
  build.progress = progress.Callback();
  build.source = options.input.string();
  const BuildingMap map = BuildMapDirectory(cloud, rooms, *encoder, build, options.out);
  progress.Finish();
  for (const auto& note : map.notes) Log(LogLevel::kInfo, note);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.quiet) {
    out << "map of " << map.layout.rooms.size() << " rooms on " << map.layout.floors.size() << " floors, encoder "
        << map.encoder.identity << "\n";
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
  app.add_option("INPUT", options->input, "Point cloud or mesh (.ply, .pcd, .xyz) with per-point labels for --encoder lexical")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", options->out, "Map directory to write (replaced atomically)")->required();
  app.add_option("--encoder", options->encoder.name, "Encoder: lexical (WordNet, no weights)")->capture_default_str();
  app.add_option("--model", options->encoder.model, "Model directory for weight-based encoders");
  app.add_option("--wordnet", options->encoder.wordnet_dir, "WordNet 3.0 database directory (default /usr/share/wordnet)");
  app.add_option("--rooms", *rooms, "Use these rooms (rooms.json or truth.json) instead of segmenting")->check(CLI::ExistingFile);
  app.add_option("--views", options->build.snap.cameras.views, "Snapshots per room")->capture_default_str();
  app.add_option("--k", options->build.kmeans.k, "Representative views per room (k-means)")->capture_default_str();
  app.add_option("--aggregation", *aggregation, "Room-to-text similarity over representatives: max or mean")
      ->capture_default_str();
  app.add_option("--cell-size", options->build.segment.maps.cell_m, "Segmentation grid cell, m")->capture_default_str();
  app.add_flag("--no-snapshots", *no_snapshots, "Do not keep the snapshot PNGs");
  return [options, aggregation, no_snapshots, rooms, &flags]() {
    BuildCommandOptions o = *options;
    o.build.aggregation = ParseAggregation(*aggregation);
    o.build.write_snapshots = !*no_snapshots;
    if (!rooms->empty()) o.rooms = *rooms;
    return RunBuild(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
