#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include <sstream>

#include "openplace/cli/commands.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/version.h"

namespace openplace::cli {

MapLoader CliMapLoader(const std::filesystem::path& wordnet_dir) {
  // Maps built with one encoder share it (WordNet and its graph load once).
  auto encoders = std::make_shared<std::map<std::string, std::shared_ptr<const Encoder>>>();
  auto encoders_mutex = std::make_shared<std::mutex>();
  MapLoader loader;
  loader.encoder = [encoders, encoders_mutex, wordnet_dir](const BuildingMap& map) {
    std::lock_guard<std::mutex> lock(*encoders_mutex);
    auto& slot = (*encoders)[map.encoder.identity];
    if (!slot) slot = EncoderForMap(map, wordnet_dir);
    return slot;
  };
  loader.calibration = [](const BuildingMap& map) -> std::optional<std::pair<Calibration, std::string>> {
    std::string path;
    try {
      Calibration c = CalibrationForMap(map, std::nullopt, &path);
      return std::make_pair(std::move(c), path);
    } catch (const FileError&) {
      throw;  // a damaged calibration file is an error, not a missing one
    } catch (const Error& e) {
      Log(LogLevel::kWarning, "map from ", map.source, ": ", e.what(), "; it answers method top1 only");
      return std::nullopt;
    }
  };
  return loader;
}

int RunServe(const ServeCommandOptions& options, const GlobalFlags& flags, std::ostream& out,
             const std::function<void(int port)>& ready) {
  (void)flags;
  (void)out;
  // The library's ServeOptions::Check refuses this too; here it is said in the command's flags.
  if (options.serve.OpenWithoutToken()) {
    throw Error("serve: --host " + options.serve.host +
                " exposes the maps to the network; give --token TOKEN (or set OPENPLACE_SERVE_TOKEN; clients send "
                "\"Authorization: Bearer TOKEN\") or --insecure to do it without one");
  }
  QueryServer server(options.maps, CliMapLoader(options.wordnet_dir), options.serve);
  const int port = server.BindToPort();
  const std::string host =
      options.serve.host.find(':') != std::string::npos ? "[" + options.serve.host + "]" : options.serve.host;
  Log(LogLevel::kInfo, "serving ", options.maps.size(), options.maps.size() == 1 ? " map" : " maps", " on http://",
      host, ":", port, "/", options.serve.token.empty() ? "" : " (bearer token required)");
  InstallHangupHandler();
  std::atomic<bool> done{false};
  // Signals are noted by their handlers; this thread acts on them.
  std::thread watcher([&] {
    while (!done) {
      if (InterruptSignal() != 0) {
        Log(LogLevel::kInfo, "stopping: requests in flight finish first");
        server.Stop();
        return;
      }
      if (TakeHangup()) server.ReloadAll();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  if (ready) ready(port);
  server.Listen();
  done = true;
  watcher.join();
  return 0;
}

Runner RegisterServe(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<ServeCommandOptions>();
  app.add_option("MAPDIR", options->maps, "Map directories (openplace build); each is named by its directory name")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--host", options->serve.host,
                 "Address to bind (loopback by default; any other needs --token or --insecure)")
      ->capture_default_str();
  app.add_option("--port", options->serve.port, "TCP port (0: any free one)")->capture_default_str();
  app.add_option("--token", options->serve.token,
                 "Require \"Authorization: Bearer TOKEN\" (default: $OPENPLACE_SERVE_TOKEN, which keeps it out of ps)");
  app.add_flag("--insecure", options->serve.insecure, "Allow a non-loopback --host without a token");
  app.add_option("--compute-slots", options->serve.compute_slots,
                 "Queries computed at once, in arrival order (0: one per hardware thread)")
      ->capture_default_str();
  app.add_option("--threads", options->serve.threads, "Connections served at once, one thread each (0: 64)")
      ->capture_default_str();
  app.add_option("--cache", options->serve.text_cache_entries, "Embedded instructions kept (LRU)")
      ->capture_default_str();
  app.add_option("--wordnet", options->wordnet_dir, "WordNet directory (lexical encoder)");
  return [options, &flags]() {
    ServeCommandOptions o = *options;
    if (o.serve.token.empty()) {
      if (const char* env = std::getenv("OPENPLACE_SERVE_TOKEN")) o.serve.token = env;
    }
    return RunServe(o, flags, std::cout);
  };
}

std::vector<std::string> DefaultReportInstructions() {
  return {"I'm feeling hungry", "I need to use the toilet", "time to sleep", "where can I wash my clothes",
          "I want to watch a movie"};
}

std::vector<std::string> ReadReportInstructions(const std::filesystem::path& path) {
  std::vector<std::string> out;
  if (std::filesystem::is_directory(path) || path.extension() == ".jsonl") {
    for (const Instruction& instruction : ReadInstructions(path)) out.push_back(instruction.text);  // a bank
    return out;
  }
  // One instruction per line; # starts a comment.
  std::istringstream in(ReadFileToString(path, size_t{16} << 20));
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line[0] != '#') out.push_back(line);
  }
  if (out.empty()) throw FileError(path.string(), "holds no instruction");
  return out;
}

int RunReport(const ReportCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const QuietInfoLogs hide_information(flags.quiet);
  const MapLoader loader = CliMapLoader(options.wordnet_dir);
  std::vector<std::shared_ptr<const ServedMap>> maps;
  for (const auto& dir : options.maps) maps.push_back(LoadServedMap(dir, loader));
  const std::vector<std::string> instructions =
      options.instructions ? ReadReportInstructions(*options.instructions) : DefaultReportInstructions();
  const std::string page = MapPageHtml(ReportJson(maps, instructions, options.thumbnails)
                                           .dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
  AtomicFile file(options.out);
  file.Write(page.data(), page.size());
  file.Commit();
  if (!flags.quiet) {
    out << "wrote " << options.out.string() << " (" << maps.size() << (maps.size() == 1 ? " map, " : " maps, ")
        << instructions.size() << " instructions answered); open it in a browser\n";
  }
  return 0;
}

Runner RegisterReport(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<ReportCommandOptions>();
  app.add_option("MAPDIR", options->maps, "Map directories (openplace build)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--out", options->out, "HTML file to write")->required();
  app.add_option("--instructions", options->instructions,
                 "Instructions to answer: one per line, or an instruction bank (.jsonl); default: five everyday ones");
  app.add_option("--thumbnails", options->thumbnails, "Views of each room embedded as pictures")->capture_default_str();
  app.add_option("--wordnet", options->wordnet_dir, "WordNet directory (lexical encoder)");
  return [options, &flags]() { return RunReport(*options, flags, std::cout); };
}

int RunExport(const ExportCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  // No encoder or calibration: an export reads what the map stores.
  ServedMap served;
  served.dir = options.map;
  served.name = std::filesystem::absolute(options.map).lexically_normal().filename().string();
  served.map = ReadMap(options.map);
  using Exporter = std::vector<std::filesystem::path> (*)(const ServedMap&, const std::filesystem::path&);
  Exporter exporter = nullptr;
  if (options.format == "ros") {
    exporter = ExportRos;
  } else if (options.format == "geojson") {
    exporter = ExportGeoJson;
  } else if (options.format == "svg") {
    exporter = ExportSvg;
  } else {
    throw Error("export: unknown format '" + options.format + "' (ros, geojson or svg)");
  }
  // The files are written as one set: into a temporary folder that then takes
  // the place of --out (export.json marks a folder an export may replace).
  std::vector<std::filesystem::path> written;
  ReplaceDirectory(options.out, "export.json", [&](const std::filesystem::path& temp) {
    nlohmann::ordered_json manifest = {{"format", options.format},
                                       {"map", std::filesystem::absolute(options.map).lexically_normal().string()},
                                       {"openplace_version", kVersion},
                                       {"files", nlohmann::ordered_json::array()}};
    for (const auto& path : exporter(served, temp)) {
      manifest["files"].push_back(path.filename().string());
      written.push_back(options.out / path.filename());
    }
    WriteFileAtomically(temp / "export.json", manifest.dump(1) + "\n");
  });
  if (!flags.quiet) {
    for (const auto& path : written) out << path.string() << "\n";
  }
  return 0;
}

Runner RegisterExport(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<ExportCommandOptions>();
  app.add_option("MAPDIR", options->map, "Map directory (openplace build)")->required()->check(CLI::ExistingDirectory);
  app.add_option("--format", options->format,
                 "ros (map_server maps, room ids, rooms.yaml with goal poses), geojson or svg")
      ->required();
  app.add_option("--out", options->out, "Directory to write into")->required();
  return [options, &flags]() { return RunExport(*options, flags, std::cout); };
}

}  // namespace openplace::cli
