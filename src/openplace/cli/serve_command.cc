#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "openplace/cli/commands.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"

namespace openplace::cli {

int RunServe(const ServeCommandOptions& options, const GlobalFlags& flags, std::ostream& out,
             const std::function<void(int port)>& ready) {
  (void)flags;
  (void)out;
  // Maps built with one encoder share it (WordNet and its graph load once).
  auto encoders = std::make_shared<std::map<std::string, std::shared_ptr<const Encoder>>>();
  auto encoders_mutex = std::make_shared<std::mutex>();
  MapLoader loader;
  const std::filesystem::path wordnet_dir = options.wordnet_dir;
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
  QueryServer server(options.maps, loader, options.serve);
  const int port = server.BindToPort();
  const std::string host = options.serve.host.find(':') != std::string::npos ? "[" + options.serve.host + "]" : options.serve.host;
  Log(LogLevel::kInfo, "serving ", options.maps.size(), options.maps.size() == 1 ? " map" : " maps", " on http://", host,
      ":", port, "/", options.serve.token.empty() ? "" : " (bearer token required)");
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
  app.add_option("--host", options->serve.host, "Address to bind (loopback by default; any other needs --token or --insecure)")
      ->capture_default_str();
  app.add_option("--port", options->serve.port, "TCP port (0: any free one)")->capture_default_str();
  app.add_option("--token", options->serve.token,
                 "Require \"Authorization: Bearer TOKEN\" (default: $OPENPLACE_SERVE_TOKEN, which keeps it out of ps)");
  app.add_flag("--insecure", options->serve.insecure, "Allow a non-loopback --host without a token");
  app.add_option("--threads", options->serve.threads, "Connections served at once, one thread each (0: 64)")
      ->capture_default_str();
  app.add_option("--cache", options->serve.text_cache_entries, "Embedded instructions kept (LRU)")->capture_default_str();
  app.add_option("--wordnet", options->wordnet_dir, "WordNet directory (lexical encoder)");
  return [options, &flags]() {
    ServeCommandOptions o = *options;
    if (o.serve.token.empty()) {
      if (const char* env = std::getenv("OPENPLACE_SERVE_TOKEN")) o.serve.token = env;
    }
    return RunServe(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
