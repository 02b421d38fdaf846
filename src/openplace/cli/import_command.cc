#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "openplace/cli/commands.h"
#include "openplace/geometry/polygon.h"
#include "openplace/plans/import.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace::cli {

int RunImport(const ImportCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  const PlanSource source = ParsePlanSource(options.source);
  ImportOptions import;
  import.partition_openings = options.openings;
  import.raster.open_boundaries = options.open_boundaries;
  if (!std::filesystem::is_directory(options.input)) {
    const ImportedPlan plan = ImportPlan(source, options.input, import);
    WriteLayout(options.out, plan.layout);
    for (const auto& note : plan.notes) Log(LogLevel::kInfo, note);
    if (!flags.quiet) {
      out << plan.name << ": " << plan.layout.rooms.size() << " rooms, " << plan.layout.doors.size() << " doors, "
          << plan.layout.objects.size() << " objects; scale " << plan.layout.metadata.value("scale_m_per_px", 0.0)
          << " m/px (" << plan.layout.metadata.value("scale_method", "") << ")\nwrote " << options.out.string() << "\n";
    }
    return 0;
  }
  // Batch: one layout per plan in the output directory, and a report.
  const std::vector<std::filesystem::path> files = PlanFiles(source, options.input);
  Require(!files.empty(), "import: no " + options.source + " plans in " + options.input.string());
  std::filesystem::create_directories(options.out);
  ProgressPrinter progress(flags);
  const ProgressCallback report = progress.Callback();
  nlohmann::ordered_json failures = nlohmann::ordered_json::array();
  std::map<std::string, int> reasons;
  int ok = 0, rooms = 0, non_simple = 0, doors = 0, windows = 0, with_openings = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    try {
      const ImportedPlan plan = ImportPlan(source, files[i], import);
      for (const auto& r : plan.layout.rooms) non_simple += IsSimple(r.polygon) ? 0 : 1;
      WriteLayout(options.out / (plan.name + ".json"), plan.layout);
      rooms += int(plan.layout.rooms.size());
      for (const auto& d : plan.layout.doors) doors += d.open ? 0 : 1;
      windows += int(plan.layout.windows.size());
      with_openings += plan.layout.metadata.value("openings", "") == "img_partition" ? 1 : 0;
      ++ok;
    } catch (const std::exception& e) {
      std::string what = e.what();
      failures.push_back({{"file", files[i].string()}, {"error", what}});
      const size_t colon = what.rfind(": ");
      ++reasons[colon == std::string::npos ? what : what.substr(colon + 2)];
    }
    if (report) report("import", double(i + 1) / double(files.size()));
  }
  progress.Finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::ordered_json doc = {{"source", options.source},
                                {"input", options.input.string()},
                                {"plans", files.size()},
                                {"imported", ok},
                                {"rooms", rooms},
                                {"non_simple_polygons", non_simple},
                                {"doors", doors},
                                {"windows", windows},
                                {"plans_with_drawn_openings", with_openings},
                                {"failed", failures.size()},
                                {"reasons", reasons},
                                {"failures", failures},
                                {"seconds", seconds}};
  WriteFileAtomically(options.out / "import_report.json", doc.dump(1) + "\n");
  if (!flags.quiet) {
    out << "imported " << ok << " of " << files.size() << " " << options.source << " plans (" << rooms << " rooms, "
        << non_simple << " non-simple polygons) in " << std::fixed << std::setprecision(1) << seconds << " s\n";
    out.unsetf(std::ios::floatfield);
    for (const auto& [reason, n] : reasons) out << "  failed " << n << "x: " << reason << "\n";
    out << "wrote " << options.out.string() << "/<plan>.json and import_report.json\n";
  }
  return 0;
}

Runner RegisterImport(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<ImportCommandOptions>();
  app.add_option("SOURCE_KIND", options->source, "ipa, r2v or cubicasa")
      ->required()
      ->check(CLI::IsMember({"ipa", "r2v", "cubicasa"}));
  app.add_option("SOURCE", options->input, "One plan file, or a folder of them (batch)")
      ->required()
      ->check(CLI::ExistingPath);
  app.add_option("--out", options->out, "layout.json for one plan; a directory for a folder")->required();
  app.add_flag("--openings", options->openings,
               "cubicasa: doors and windows from the plan's drawing, img_partition/<id>.png beside annotation/ "
               "(used when its walls agree with the raster's)");
  app.add_flag("--open-boundaries", options->open_boundaries,
               "cubicasa: rooms that meet with no wall between them (open kitchens, halls) are joined by open "
               "connections, and scans of the plan (synth --layout) have no wall there");
  return [options, &flags]() { return RunImport(*options, flags, std::cout); };
}

}  // namespace openplace::cli
