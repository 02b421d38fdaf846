#include <chrono>
#include <iomanip>
#include <map>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/io/layout.h"
#include "openplace/io/png.h"
#include "openplace/synth/topdown.h"
#include "openplace/util/error.h"

namespace openplace::cli {

void PrintBuildingSummary(const synth::SynthResult& result, std::ostream& out) {
  const BuildingLayout& t = result.truth;
  out << "floors: " << t.floors.size() << "\n";
  for (const FloorInfo& f : t.floors) {
    std::map<std::string, int> types;
    int rooms = 0;
    double area = 0;
    for (const RoomInfo& r : t.rooms) {
      if (r.floor != f.index) continue;
      ++types[r.type];
      ++rooms;
      area += Area(r.polygon);
    }
    out << "  floor " << f.index << ": z " << std::fixed << std::setprecision(2) << f.z_floor << " to " << f.z_ceiling
        << " m, " << rooms << " rooms, " << std::setprecision(1) << area << " m^2 (";
    bool first = true;
    for (const auto& [type, n] : types) {
      out << (first ? "" : ", ") << n << " " << type;
      first = false;
    }
    out << ")\n";
  }
  int doors = 0, openings = 0;
  for (const DoorInfo& d : t.doors) (d.open ? openings : doors) += 1;
  out << "doors: " << doors << ", open-plan openings: " << openings << ", windows: " << t.windows.size()
      << ", objects: " << t.objects.size() << "\n";
  out << "points: " << result.cloud.size() << "\n";
  std::map<int32_t, size_t> histogram;
  for (int32_t l : result.cloud.labels) ++histogram[l];
  out << "points by class:";
  for (const auto& [label, n] : histogram) {
    const auto it = result.cloud.class_names.find(label);
    out << " " << (it == result.cloud.class_names.end() ? std::to_string(label) : it->second) << "=" << n;
  }
  out << "\n";
  out.unsetf(std::ios::floatfield);
}

int RunSynth(const SynthCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  synth::SynthOptions synth = options.synth;
  ProgressPrinter progress(flags);
  synth.sampling.progress = progress.Callback();
  std::optional<BuildingLayout> layout;
  if (options.layout) layout = ReadLayout(*options.layout);
  const synth::SynthResult result = synth::Synthesize(synth, layout ? &*layout : nullptr);
  progress.Finish();
  synth::WriteSynthOutput(options.out, result);
  if (options.preview) {
    for (const FloorInfo& f : result.truth.floors) {
      WritePng(options.out / ("floor" + std::to_string(f.index) + "_topdown.png"),
               synth::RenderTopDown(result.cloud, result.truth, f.index));
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.quiet) {
    PrintBuildingSummary(result, out);
    out << "wrote " << (options.out / "scan.ply").string() << ", scan.labels.json, truth.json in " << std::fixed
        << std::setprecision(2) << seconds << " s\n";
    out.unsetf(std::ios::floatfield);
  }
  return 0;
}

Runner RegisterSynth(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<SynthCommandOptions>();
  auto sampling = std::make_shared<std::string>("scanner");
  auto layout = std::make_shared<std::string>();
  auto points = std::make_shared<uint64_t>(0);
  auto density = std::make_shared<double>(0);
  app.add_option("--seed", options->synth.seed, "Random seed; the same seed gives the same files")
      ->capture_default_str();
  app.add_option("--out", options->out, "Output directory")->required();
  app.add_option("--floors", options->synth.plan.floors, "Number of floors (1-4)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4));
  app.add_option("--rooms-per-floor", options->synth.plan.rooms_per_floor, "Rooms per floor (4-30)")
      ->capture_default_str()
      ->check(CLI::Range(4, 30));
  auto* points_opt =
      app.add_option("--points", *points, "Scale the scan to exactly this many points (1 to 30 million typical)")
          ->check(CLI::Range(uint64_t{1}, uint64_t{200'000'000}));
  auto* density_opt =
      app.add_option("--density", *density, "Points per square metre of surface")->check(CLI::Range(0.1, 1e6));
  points_opt->excludes(density_opt);
  app.add_option("--noise-m", options->synth.sampling.noise_m, "Gaussian noise per axis, metres")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.2));
  app.add_option("--outliers", options->synth.sampling.outlier_fraction, "Fraction of outlier points")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.1));
  app.add_option("--sampling", *sampling, "scanner (ray-cast stations, default) or uniform")
      ->check(CLI::IsMember({"scanner", "uniform"}));
  app.add_option("--layout", *layout, "Build from this layout JSON instead of a procedural plan")
      ->check(CLI::ExistingFile);
  app.add_option("--threads", options->synth.sampling.threads, "Worker threads (0: all cores)")->capture_default_str();
  app.add_flag(
      "--no-ceiling", [options](int64_t) { options->synth.ceiling = false; }, "Leave the ceilings out");
  app.add_option(
         "--upper-floor-share", options->synth.upper_floor_share,
         "Floors above the ground keep the rooms in this share of the building's length (a smaller upper floor)")
      ->capture_default_str();
  app.add_option("--corner-chamfer", options->synth.corner_chamfer_m,
                 "Cut the building's outer corners at 45 degrees by this many metres (diagonal walls)")
      ->capture_default_str();
  app.add_option("--corner-arc", options->synth.corner_arc_m,
                 "Round the building's outer corners into quarter circles of this radius in metres (curved walls)")
      ->capture_default_str();
  app.add_option("--interior-wall-m", options->synth.interior_wall_thickness_m,
                 "Interior wall thickness in metres (default: drawn from the seed, 0.1-0.18)")
      ->check(CLI::Range(0.05, 0.5));
  app.add_option("--exterior-wall-m", options->synth.exterior_wall_thickness_m,
                 "Exterior wall thickness in metres (default: drawn from the seed, 0.2-0.3)")
      ->check(CLI::Range(0.05, 0.6));
  app.add_option("--wall-cavity", options->synth.wall_cavity_m,
                 "Build walls at least this plus 0.1 m thick as two leaves with a hollow of this width between them")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.4));
  app.add_flag("--double-height-room", options->synth.double_height_room,
               "The ground floor's living room rises through the storey above (2 or more floors)");
  app.add_flag("--stairs", options->synth.stairs, "A flight of stairs in the ground floor's corridor");
  app.add_flag("--kitchen-counter", options->synth.kitchen_counter,
               "Open-plan kitchens get a counter along the open side");
  app.add_flag("--preview", options->preview, "Also write floor<K>_topdown.png pictures");
  return [options, sampling, layout, points, density, &flags]() {
    SynthCommandOptions o = *options;
    o.synth.sampling.mode = *sampling == "uniform" ? synth::SamplingMode::kUniform : synth::SamplingMode::kScanner;
    if (!layout->empty()) o.layout = *layout;
    if (*points > 0) o.synth.sampling.target_points = *points;
    if (*density > 0) o.synth.sampling.density_per_m2 = *density;
    return RunSynth(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
