#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "openplace/cli/commands.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/io/png.h"
#include "openplace/segment/segment.h"
#include "openplace/synth/topdown.h"

namespace openplace::cli {

// The main job on the built-in default: generate a synthetic two-floor
// building, segment it into rooms and score them against the ground truth,
// build a map (snap + lexical encoder), and ask it three everyday questions
// with the shipped calibration.
int RunDemo(const DemoCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  SynthCommandOptions synth;
  synth.out = options.out;
  synth.synth.seed = options.seed;
  synth.synth.plan.floors = 2;
  synth.synth.plan.rooms_per_floor = 9;
  synth.synth.sampling.target_points = 1'500'000;
  synth.preview = true;
  out << "openplace demo: a synthetic 2-floor building (seed " << options.seed << ") in " << options.out.string()
      << "\n";
  GlobalFlags loud = flags;
  loud.quiet = false;  // the demo always prints its summary
  RunSynth(synth, loud, out);

  const auto start = std::chrono::steady_clock::now();
  SegmentCommandOptions segment;
  segment.input = options.out / "scan.ply";
  segment.out = options.out / "segmentation";
  out << "\nsegmenting " << segment.input.string() << "\n";
  RunSegment(segment, loud, out);
  const LayoutEvaluation eval =
      EvaluateLayouts(ReadLayout(segment.out / "rooms.json"), ReadLayout(options.out / "truth.json"));
  out << "\nrooms against the ground truth:\nfloor      pred truth    AP50    P@.5    R@.5   F1@.5    mIoU  area-P  "
         "area-R\n";
  for (const auto& [index, m] : eval.floors) PrintMetricsRow(out, std::to_string(index), m);
  PrintMetricsRow(out, "overall", eval.overall);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out << std::fixed << std::setprecision(2) << "segmented and scored in " << seconds
      << " s; pictures: " << (segment.out / "floor0_overlay.png").string() << "\n";
  out.unsetf(std::ios::floatfield);

  BuildCommandOptions build;
  build.input = segment.input;
  build.rooms = segment.out / "rooms.json";  // the rooms (and doors) just found: segmented once
  build.frame.up = "z";                      // and its frame, which segment has reported
  build.frame.units = "m";
  build.out = options.out / "map";
  out << "\nbuilding the map " << build.out.string() << " (snapshots, lexical encoder)\n";
  GlobalFlags quiet = flags;
  quiet.quiet = true;
  RunBuild(build, quiet, out);
  const BuildingMap map = ReadMap(build.out);
  const BuildingLayout truth = ReadLayout(options.out / "truth.json");
  const auto truth_types = RoomTruthTypes(map, truth);
  std::map<int, std::string> truth_of;
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
    truth_of[map.layout.rooms[i].id] = truth_types[i].empty() ? "?" : truth_types[i].front();
  }
  out << map.layout.rooms.size() << " rooms in the map\n";
  for (const std::string instruction : {"I'm feeling hungry", "I need to use the toilet", "time to sleep"}) {
    QueryCommandOptions query;
    query.map = build.out;
    query.instruction = instruction;
    std::ostringstream text;
    RunQuery(query, loud, text);
    out << "\n" << text.str();
    // What the chosen rooms really are.
    query.json = true;
    std::ostringstream json;
    RunQuery(query, quiet, json);
    const auto j = nlohmann::json::parse(json.str());
    out << "  (truth:";
    for (const auto& room : j["rooms"]) out << " " << room["id"].get<int>() << "=" << truth_of[room["id"].get<int>()];
    out << ")\n";
  }
  ReportCommandOptions report;
  report.maps = {build.out};
  report.out = options.out / "report.html";
  RunReport(report, quiet, out);
  const std::string page = std::filesystem::absolute(report.out).lexically_normal().string();
  out << "\nthe map page with these answers: " << page << " (open it in a browser: file://" << page << ")\n"
      << "to ask your own questions, serve the map and open http://127.0.0.1:8080/:\n"
      << "  openplace serve " << build.out.string() << "\n";
  return 0;
}

Runner RegisterDemo(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<DemoCommandOptions>();
  app.add_option("--out", options->out, "Output directory")->capture_default_str();
  app.add_option("--seed", options->seed, "Seed of the demo building")->capture_default_str();
  return [options, &flags]() { return RunDemo(*options, flags, std::cout); };
}

}  // namespace openplace::cli
