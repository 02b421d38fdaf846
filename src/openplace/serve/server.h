#pragma once
// `openplace serve`: maps built once, asked many times over HTTP by a robot's
// navigation stack (docs/API.md). Maps, encoders and calibrations load once;
// queries run concurrently on a bounded thread pool; text embeddings of
// repeated instructions are cached; a rebuilt map is swapped in atomically
// (queries in flight finish on the old one).
#include <Eigen/Core>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "openplace/detect/map.h"
#include "openplace/encode/encoder.h"
#include "openplace/select/calibration_file.h"
#include "openplace/select/query.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace openplace {

// One map as the server holds it: fused with its calibration and ready for
// queries, with what its endpoints answer precomputed.
struct ServedMap {
  std::string name;  // the directory's name: /maps/<name>/...
  std::filesystem::path dir;
  BuildingMap map;
  std::shared_ptr<const Encoder> encoder;
  std::optional<Calibration> calibration;  // none: only method top1 answers
  std::string calibration_path;
  TypeTexts type_texts;                 // what instructions are typed against
  std::map<int, std::string> overlays;  // floor -> floor<K>_overlay.png bytes
};

// What the server needs to load a map directory: the encoder for its
// identity (shared between maps) and its calibration. The CLI's loader picks
// them as `openplace query` does; tests give their own.
struct MapLoader {
  std::function<std::shared_ptr<const Encoder>(const BuildingMap&)> encoder;
  // The calibration for the map and its path; nullopt when none exists.
  std::function<std::optional<std::pair<Calibration, std::string>>(const BuildingMap&)> calibration;
};

// Reads `dir` (throws FileError / Error as ReadMap does).
std::shared_ptr<const ServedMap> LoadServedMap(const std::filesystem::path& dir, const MapLoader& loader);

// Bounded least-recently-used cache of text embeddings; thread-safe.
class TextCache {
 public:
  explicit TextCache(size_t capacity) : capacity_(capacity) {}
  std::optional<Eigen::VectorXf> Find(const std::string& key);
  void Insert(const std::string& key, Eigen::VectorXf value);
  size_t size() const;
  size_t hits() const;
  size_t misses() const;

 private:
  using Entry = std::pair<std::string, Eigen::VectorXf>;
  size_t capacity_;
  mutable std::mutex mutex_;
  std::list<Entry> order_;  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  size_t hits_ = 0, misses_ = 0;
};

// Admits at most `slots` holders at a time, strictly in arrival order. The
// query work goes through one: with a thread per kept-alive connection (64),
// letting every request compute at once leaves the order to the kernel's
// scheduler, whose time slices give the slowest requests several times the
// median latency; in arrival order a request waits only for those before it.
class FifoGate {
 public:
  explicit FifoGate(size_t slots) : slots_(slots < 1 ? 1 : slots) {}
  void Enter();
  void Leave();
  size_t waiting() const;  // holders queued behind the full slots
  // Enter() on construction, Leave() on destruction.
  class Hold {
   public:
    explicit Hold(FifoGate& gate) : gate_(gate) { gate_.Enter(); }
    ~Hold() { gate_.Leave(); }
    Hold(const Hold&) = delete;
    Hold& operator=(const Hold&) = delete;

   private:
    FifoGate& gate_;
  };

 private:
  struct Waiter {
    std::condition_variable cv;
    bool admitted = false;
  };
  mutable std::mutex mutex_;
  size_t slots_, inside_ = 0;
  std::deque<Waiter*> queue_;
};

struct ServeOptions {
  std::string host = "127.0.0.1";       // loopback by default
  int port = 8080;                      // 0: any free port (BindToPort says which)
  std::string token;                    // required as "Authorization: Bearer TOKEN" when set
  bool insecure = false;                // allow a non-loopback host without a token
  int threads = 0;                      // connections served at once (a kept-alive one holds its thread); 0: 64
  int compute_slots = 0;                // queries computed at once, in arrival order (FifoGate); 0: hardware threads
  size_t text_cache_entries = 4096;     // embedded instructions kept
  size_t max_body_bytes = 16 * 1024;    // larger request bodies get 413
  size_t max_instruction_chars = 1000;  // longer instructions get 400
  int read_timeout_s = 5;               // a client that sends nothing for this long is dropped
  int write_timeout_s = 5;
  int keep_alive_timeout_s = 5;
  // A host other than loopback with neither a token nor `insecure`: what
  // Check refuses, and what a front end may refuse first in its own words.
  bool OpenWithoutToken() const;
  // Throws Error: OpenWithoutToken(), a port outside [0, 65535], a negative
  // thread count or timeout.
  void Check() const;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool IsLoopbackHost(const std::string& host);
// Equal strings, in time that depends only on their lengths.
bool ConstantTimeEquals(const std::string& a, const std::string& b);

struct Route {
  std::string method;  // "GET", "POST"
  std::string path;    // OpenAPI style: /maps/{name}/query
};

class QueryServer {
 public:
  // Loads every map directory (names must differ); throws on the first that fails.
  QueryServer(const std::vector<std::filesystem::path>& map_dirs, MapLoader loader, ServeOptions options);
  ~QueryServer();
  QueryServer(const QueryServer&) = delete;
  QueryServer& operator=(const QueryServer&) = delete;

  // Binds the socket; returns the port (the chosen one when options.port is 0).
  // Throws Error when the address cannot be bound.
  int BindToPort();
  // Serves until Stop(); requests in flight finish first.
  void Listen();
  void Stop();
  bool IsRunning() const;
  // Re-reads every map from its directory (SIGHUP); a map that fails to load
  // keeps its old version, and the failure is logged as a warning.
  void ReloadAll();

  // Every route the server answers, for docs and the OpenAPI check.
  static std::vector<Route> Routes();
  const TextCache& text_cache() const { return cache_; }

 private:
  std::shared_ptr<const ServedMap> Find(const std::string& name) const;
  std::vector<std::shared_ptr<const ServedMap>> All() const;
  // Swaps in a freshly loaded `name`; throws when it cannot be loaded.
  void Reload(const std::string& name);
  nlohmann::ordered_json Query(const ServedMap& map, const nlohmann::json& body);
  Eigen::VectorXf Embed(const ServedMap& map, const std::string& instruction);
  using RouteHandler = std::function<void(const httplib::Request&, httplib::Response&)>;
  using MapHandler = std::function<void(const ServedMap&, const httplib::Request&, httplib::Response&)>;
  void InstallRoutes();
  // Authorisation, the access log and JSON bodies for httplib's own errors.
  void InstallGuards();
  // Runs `handler` on the map the route names (capture `name_group`; none:
  // the only map), answering JSON errors for whatever goes wrong.
  RouteHandler MapRoute(std::optional<size_t> name_group, MapHandler handler);

  MapLoader loader_;
  ServeOptions options_;
  mutable std::mutex maps_mutex_;
  std::vector<std::string> order_;  // map names as given
  std::map<std::string, std::shared_ptr<const ServedMap>> maps_;
  TextCache cache_;
  FifoGate compute_;
  std::unique_ptr<httplib::Server> http_;
};

// GET /maps/<name>/rooms: floors and rooms (polygons in metres, types and
// their probabilities, areas, goals).
nlohmann::ordered_json RoomsJson(const ServedMap& map);
// GET /maps/<name>/rooms?format=geojson: a GeoJSON FeatureCollection of the
// rooms (of `floor` only when given), coordinates in the map's metres.
nlohmann::ordered_json RoomsGeoJson(const ServedMap& map, std::optional<int> floor);
// GET /: the map page (self-contained HTML). With `embedded_json` inside
// ({"maps": [{"name", "rooms": RoomsJson plus "thumbnails" per room,
// "answers": [query documents]}]}) it is a report that needs no server.
std::string MapPageHtml(const std::string& embedded_json = "");
// A report's data (`openplace report`): each map's rooms, with up to
// `thumbnails` of each room's views as PNG data URIs, and the answers to
// `instructions` with the default query options.
nlohmann::ordered_json ReportJson(const std::vector<std::shared_ptr<const ServedMap>>& maps,
                                  const std::vector<std::string>& instructions, int thumbnails);
// The map-relative path of view `k` of the room with `room_id`, or nullopt
// (no such room or view, or a path in map.json that leaves the map).
std::optional<std::filesystem::path> RoomViewPath(const ServedMap& map, int room_id, size_t k);

}  // namespace openplace
