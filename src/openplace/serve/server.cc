#include "openplace/serve/server.h"

#include <httplib.h>

#include <sys/socket.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "openplace/encode/lookup.h"
#include "openplace/geometry/polygon.h"
#include "openplace/select/query_json.h"
#include "openplace/serve/query_request.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/version.h"

namespace openplace {

namespace {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

constexpr size_t kMaxOverlayBytes = size_t{64} << 20;
constexpr size_t kDefaultThreads = 64;

ojson Point(const Vec2& p) { return ojson::array({std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000}); }

void SendJson(httplib::Response& res, int status, const ojson& body) {
  res.status = status;
  // Messages may quote the client's bytes, which need not be UTF-8.
  res.set_content(body.dump(-1, ' ', false, ojson::error_handler_t::replace), "application/json");
}

void SendError(httplib::Response& res, int status, const std::string& message, const std::string& field = "") {
  ojson body = {{"error", message}};
  if (!field.empty()) body["field"] = field;
  SendJson(res, status, body);
}

// Request start times for the access log: a request is read, handled and
// logged on one thread.
thread_local std::chrono::steady_clock::time_point request_start;

}  // namespace

// --- maps -------------------------------------------------------------------

std::shared_ptr<const ServedMap> LoadServedMap(const std::filesystem::path& dir, const MapLoader& loader) {
  auto served = std::make_shared<ServedMap>();
  served->dir = dir;
  served->name = std::filesystem::absolute(dir).lexically_normal().filename().string();
  if (served->name.empty())
    served->name = std::filesystem::absolute(dir).lexically_normal().parent_path().filename().string();
  served->map = ReadMap(dir);
  served->encoder = loader.encoder(served->map);
  if (auto c = loader.calibration(served->map)) {
    served->calibration = std::move(c->first);
    served->calibration_path = c->second;
    ApplyFusion(served->map, served->calibration->scoring.fusion);
  }
  served->type_texts = served->calibration && served->calibration->type_texts.rows.rows() > 0
                           ? served->calibration->type_texts
                           : TypeTexts::PerType(EncodeTypes(*served->encoder, served->map.vocabulary));
  for (const FloorInfo& floor : served->map.layout.floors) {
    const auto png = dir / ("floor" + std::to_string(floor.index) + "_overlay.png");
    if (std::filesystem::exists(png)) served->overlays[floor.index] = ReadFileToString(png, kMaxOverlayBytes);
  }
  return served;
}

ojson RoomsJson(const ServedMap& served) {
  const BuildingMap& map = served.map;
  ojson floors = ojson::array();
  for (const FloorInfo& f : map.layout.floors) {
    floors.push_back({{"floor", f.index},
                      {"z_floor", f.z_floor},
                      {"z_ceiling", f.z_ceiling},
                      {"overlay", served.overlays.count(f.index) > 0}});
  }
  ojson rooms = ojson::array();
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
    const RoomInfo& info = map.layout.rooms[i];
    const MapRoom& room = map.rooms[i];
    ojson polygon = ojson::array();
    for (const Vec2& p : info.polygon) polygon.push_back(Point(p));
    ojson probabilities = ojson::object();
    for (size_t t = 0; t < room.type_probabilities.size() && t < map.posterior_types.size(); ++t) {
      probabilities[map.posterior_types[t]] = room.type_probabilities[t];
    }
    ojson evidence = ojson::array();
    if (room.has_shape()) evidence.push_back("shape");
    if (room.embedding.informative()) evidence.push_back("views");
    rooms.push_back({{"id", info.id},
                     {"floor", info.floor},
                     {"type", info.type},
                     {"type_probabilities", probabilities},
                     {"evidence", evidence},
                     {"area_m2", std::round(Area(info.polygon) * 100) / 100},
                     {"centroid", Point(Centroid(info.polygon))},
                     {"goal", Point(room.goal)},
                     {"views", room.snapshots.size()},
                     {"polygon", polygon}});
  }
  ojson doors = ojson::array();
  for (const DoorInfo& d : map.layout.doors) {
    doors.push_back({{"floor", d.floor},
                     {"rooms", ojson::array({d.room_a, d.room_b})},
                     {"position", Point(d.position)},
                     {"width", d.width}});
  }
  return {{"map", served.name}, {"typing", map.Typing()}, {"floors", floors}, {"doors", doors}, {"rooms", rooms}};
}

ojson RoomsGeoJson(const ServedMap& served, std::optional<int> floor) {
  const BuildingMap& map = served.map;
  ojson features = ojson::array();
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
    const RoomInfo& info = map.layout.rooms[i];
    if (floor && info.floor != *floor) continue;
    ojson ring = ojson::array();
    for (const Vec2& p : info.polygon) ring.push_back(Point(p));
    if (!info.polygon.empty()) ring.push_back(Point(info.polygon.front()));  // GeoJSON rings are closed
    features.push_back({{"type", "Feature"},
                        {"id", info.id},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", ojson::array({ring})}}},
                        {"properties",
                         {{"id", info.id},
                          {"floor", info.floor},
                          {"type", info.type},
                          {"area_m2", std::round(Area(info.polygon) * 100) / 100},
                          {"goal", Point(map.rooms[i].goal)}}}});
  }
  ojson out = {{"type", "FeatureCollection"}, {"features", features}};
  if (floor) out["floor"] = *floor;
  return out;
}

std::optional<std::filesystem::path> RoomViewPath(const ServedMap& served, int room_id, size_t k) {
  const MapRoom* room = served.map.FindRoom(room_id);
  if (room == nullptr || k >= room->snapshots.size()) return std::nullopt;
  const std::filesystem::path relative = std::filesystem::path(room->snapshots[k]).lexically_normal();
  if (relative.empty() || relative.is_absolute() || *relative.begin() == "..") return std::nullopt;
  return relative;
}

namespace {
std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t a = static_cast<unsigned char>(bytes[i]);
    const uint32_t b = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const uint32_t c = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const uint32_t v = (a << 16) | (b << 8) | c;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[v & 63] : '=';
  }
  return out;
}
}  // namespace

ojson ReportJson(const std::vector<std::shared_ptr<const ServedMap>>& maps,
                 const std::vector<std::string>& instructions, int thumbnails) {
  ojson out_maps = ojson::array();
  for (const auto& served : maps) {
    ojson rooms = RoomsJson(*served);
    for (ojson& room : rooms["rooms"]) {
      ojson pictures = ojson::array();
      for (int k = 0; k < thumbnails; ++k) {
        const auto path = RoomViewPath(*served, room["id"].get<int>(), size_t(k));
        if (!path || !std::filesystem::exists(served->dir / *path)) break;
        pictures.push_back("data:image/png;base64," + Base64(ReadFileToString(served->dir / *path, size_t{16} << 20)));
      }
      room["thumbnails"] = pictures;
    }
    ojson answers = ojson::array();
    for (const std::string& instruction : instructions) {
      QueryOptions options;
      if (!served->calibration) options.method = ConformalMethod::kTop1;
      const Eigen::VectorXf text = served->encoder->EncodeTexts({instruction}).row(0).transpose();
      const QueryResult r = QueryEmbedded(served->map, served->calibration ? &*served->calibration : nullptr,
                                          instruction, text, served->type_texts, options);
      answers.push_back(QueryResultJson(r, served->calibration_path));
    }
    out_maps.push_back({{"name", served->name}, {"rooms", rooms}, {"answers", answers}});
  }
  return {{"maps", out_maps}};
}

// --- cache ------------------------------------------------------------------

std::optional<Eigen::VectorXf> TextCache::Find(const std::string& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = index_.find(key);
  if (it == index_.end()) {
    ++misses_;
    return std::nullopt;
  }
  ++hits_;
  order_.splice(order_.begin(), order_, it->second);
  return it->second->second;
}

void TextCache::Insert(const std::string& key, Eigen::VectorXf value) {
  if (capacity_ == 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (const auto it = index_.find(key); it != index_.end()) {
    it->second->second = std::move(value);
    order_.splice(order_.begin(), order_, it->second);
    return;
  }
  order_.emplace_front(key, std::move(value));
  index_[key] = order_.begin();
  while (order_.size() > capacity_) {
    index_.erase(order_.back().first);
    order_.pop_back();
  }
}

size_t TextCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return order_.size();
}
size_t TextCache::hits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}
size_t TextCache::misses() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return misses_;
}

// --- options ----------------------------------------------------------------

bool IsLoopbackHost(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

bool ConstantTimeEquals(const std::string& a, const std::string& b) {
  const size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

bool ServeOptions::OpenWithoutToken() const { return !IsLoopbackHost(host) && token.empty() && !insecure; }

void ServeOptions::Check() const {
  Require(!host.empty(), "serve: the host is empty");
  Require(port >= 0 && port <= 65535, "serve: the port must be in [0, 65535]");
  Require(threads >= 0, "serve: the thread count must not be negative");
  Require(compute_slots >= 0, "serve: the compute slot count must not be negative");
  Require(read_timeout_s > 0 && write_timeout_s > 0 && keep_alive_timeout_s > 0, "serve: timeouts must be positive");
  Require(max_body_bytes > 0 && max_instruction_chars > 0, "serve: size limits must be positive");
  if (OpenWithoutToken()) {
    throw Error("serve: binding " + host +
                " exposes the maps to the network; set a token (clients then send \"Authorization: Bearer TOKEN\"), "
                "or insecure to do it without one");
  }
}

// --- server -----------------------------------------------------------------

std::vector<Route> QueryServer::Routes() {
  return {{"GET", "/"},
          {"GET", "/health"},
          {"GET", "/maps"},
          {"GET", "/maps/{name}/rooms"},
          {"POST", "/maps/{name}/query"},
          {"GET", "/maps/{name}/floors/{floor}/overlay.png"},
          {"POST", "/maps/{name}/reload"},
          {"GET", "/maps/{name}/rooms/{id}/views/{view}.png"},
          {"GET", "/rooms"},
          {"POST", "/query"}};
}

QueryServer::QueryServer(const std::vector<std::filesystem::path>& map_dirs, MapLoader loader, ServeOptions options)
    : loader_(std::move(loader)),
      options_(std::move(options)),
      cache_(options_.text_cache_entries),
      compute_(options_.compute_slots > 0 ? size_t(options_.compute_slots)
                                          : std::max<size_t>(1, std::thread::hardware_concurrency())) {
  options_.Check();
  Require(!map_dirs.empty(), "serve: no map directories given");
  for (const auto& dir : map_dirs) {
    std::shared_ptr<const ServedMap> served = LoadServedMap(dir, loader_);
    if (maps_.count(served->name)) {
      throw Error("serve: two maps are named '" + served->name + "' (" + maps_.at(served->name)->dir.string() +
                  " and " + dir.string() + "); maps are named by their directory");
    }
    order_.push_back(served->name);
    maps_[served->name] = std::move(served);
  }
  http_ = std::make_unique<httplib::Server>();
  InstallRoutes();
}

QueryServer::~QueryServer() {
  if (http_ && http_->is_running()) http_->stop();
}

std::shared_ptr<const ServedMap> QueryServer::Find(const std::string& name) const {
  std::lock_guard<std::mutex> lock(maps_mutex_);
  const auto it = maps_.find(name);
  return it == maps_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<const ServedMap>> QueryServer::All() const {
  std::lock_guard<std::mutex> lock(maps_mutex_);
  std::vector<std::shared_ptr<const ServedMap>> out;
  for (const auto& name : order_) out.push_back(maps_.at(name));
  return out;
}

void QueryServer::Reload(const std::string& name) {
  const std::shared_ptr<const ServedMap> old = Find(name);
  Require(old != nullptr, "no map named '" + name + "'");
  std::shared_ptr<const ServedMap> fresh = LoadServedMap(old->dir, loader_);
  std::lock_guard<std::mutex> lock(maps_mutex_);
  maps_[name] = std::move(fresh);  // queries holding the old one finish on it
}

void QueryServer::ReloadAll() {
  for (const auto& served : All()) {
    try {
      Reload(served->name);
      Log(LogLevel::kInfo, "reloaded map ", served->name, " from ", served->dir.string());
    } catch (const std::exception& e) {
      Log(LogLevel::kWarning, "map ", served->name, " kept its old version: ", e.what());
    }
  }
}

Eigen::VectorXf QueryServer::Embed(const ServedMap& served, const std::string& instruction) {
  const std::string key = served.encoder->Identity() + '\n' + instruction;
  if (auto hit = cache_.Find(key)) return *hit;
  Eigen::VectorXf text;
  if (served.encoder->Name() == "clip") {
    // A CLIP pass sets OpenBLAS's threads and runs its own team: one at a time.
    static std::mutex clip_mutex;
    std::lock_guard<std::mutex> lock(clip_mutex);
    text = served.encoder->EncodeTexts({instruction}).row(0).transpose();
  } else {
    text = served.encoder->EncodeTexts({instruction}).row(0).transpose();
  }
  cache_.Insert(key, text);
  return text;
}

void FifoGate::Enter() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (inside_ < slots_ && queue_.empty()) {
    ++inside_;
    return;
  }
  Waiter self;
  queue_.push_back(&self);
  self.cv.wait(lock, [&] { return self.admitted; });
}

size_t FifoGate::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size();
}

void FifoGate::Leave() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) {
    --inside_;
    return;
  }
  // The slot passes straight to the longest waiter (inside_ stays the same).
  Waiter* next = queue_.front();
  queue_.pop_front();
  next->admitted = true;
  next->cv.notify_one();
}

ojson QueryServer::Query(const ServedMap& served, const json& body) {
  std::string instruction;
  const QueryOptions options = ParseQueryBody(body, options_.max_instruction_chars, instruction);
  if (!served.calibration && options.method != ConformalMethod::kTop1) {
    throw BadRequest{"map " + served.name + " has no calibration: only method top1 answers", "method"};
  }
  FifoGate::Hold hold(compute_);
  const Eigen::VectorXf text = Embed(served, instruction);
  const QueryResult r = QueryEmbedded(served.map, served.calibration ? &*served.calibration : nullptr, instruction,
                                      text, served.type_texts, options);
  return QueryResultJson(r, served.calibration_path);
}

namespace {

void ConfigureTransport(httplib::Server& s, const ServeOptions& options) {
  // cpp-httplib gives a kept-alive connection its thread until it closes, so
  // the pool bounds the connections served at once; the work itself is
  // bounded by the cores. Further connections wait in the queue.
  const size_t threads = options.threads > 0 ? size_t(options.threads) : kDefaultThreads;
  s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.set_payload_max_length(options.max_body_bytes);
  s.set_read_timeout(options.read_timeout_s, 0);
  s.set_write_timeout(options.write_timeout_s, 0);
  s.set_keep_alive_timeout(options.keep_alive_timeout_s);
  // No cap on the requests of one kept-alive connection (cpp-httplib's is 5):
  // a closed connection must reconnect and wait for a pool thread, which
  // every other kept-alive connection holds. Idle ones still time out.
  s.set_keep_alive_max_count(std::numeric_limits<size_t>::max());
  s.set_tcp_nodelay(true);  // answers are small: Nagle with delayed ACKs would add 40 ms to each
}

// A path segment the route's pattern matched as digits, as a number (a
// client may send more digits than fit).
size_t PathNumber(const std::string& digits, const std::string& field) {
  try {
    return size_t(std::stoul(digits));
  } catch (const std::exception&) {
    throw BadRequest{"'" + field + "' is out of range", field};
  }
}

void SendRooms(const ServedMap& served, const httplib::Request& req, httplib::Response& res) {
  const std::string format = req.has_param("format") ? req.get_param_value("format") : "json";
  if (format == "json") return SendJson(res, 200, RoomsJson(served));
  if (format != "geojson") throw BadRequest{"format must be json or geojson", "format"};
  std::optional<int> floor;
  if (req.has_param("floor")) {
    const std::string f = req.get_param_value("floor");
    size_t used = 0;
    try {
      floor = std::stoi(f, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != f.size()) throw BadRequest{"floor must be an integer", "floor"};
  }
  res.status = 200;
  res.set_content(RoomsGeoJson(served, floor).dump(), "application/geo+json");
}

void SendOverlay(const ServedMap& served, const httplib::Request& req, httplib::Response& res) {
  const std::string text = req.matches[2].str();
  const bool negative = !text.empty() && text[0] == '-';
  const long floor = long(PathNumber(negative ? text.substr(1) : text, "floor")) * (negative ? -1 : 1);
  const auto it = served.overlays.find(int(floor));
  if (it == served.overlays.end()) {
    return SendError(res, 404, "map " + served.name + " has no overlay of floor " + text, "floor");
  }
  res.set_content(it->second, "image/png");
}

void SendView(const ServedMap& served, const httplib::Request& req, httplib::Response& res) {
  const size_t id = PathNumber(req.matches[2].str(), "id");
  const auto path = id > size_t(std::numeric_limits<int>::max())
                        ? std::nullopt
                        : RoomViewPath(served, int(id), PathNumber(req.matches[3].str(), "view"));
  if (!path || !std::filesystem::exists(served.dir / *path)) {
    return SendError(res, 404, "room " + std::to_string(id) + " of map " + served.name + " has no such view", "view");
  }
  res.set_content(ReadFileToString(served.dir / *path, size_t{16} << 20), "image/png");
}

}  // namespace

void QueryServer::InstallGuards() {
  httplib::Server& s = *http_;
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    request_start = std::chrono::steady_clock::now();
    if (options_.token.empty() || req.path == "/" || req.path == "/health")
      return httplib::Server::HandlerResponse::Unhandled;
    const std::string header = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    const bool ok = header.size() > prefix.size() && header.compare(0, prefix.size(), prefix) == 0 &&
                    ConstantTimeEquals(header.substr(prefix.size()), options_.token);
    if (ok) return httplib::Server::HandlerResponse::Unhandled;
    res.set_header("WWW-Authenticate", "Bearer");
    SendError(res, 401, "missing or wrong bearer token (send \"Authorization: Bearer TOKEN\")");
    return httplib::Server::HandlerResponse::Handled;
  });
  s.set_logger([](const httplib::Request& req, const httplib::Response& res) {
    const auto us =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - request_start);
    Log(LogLevel::kInfo, req.method, " ", req.path, " ", res.status, " ", us.count(), " us");
  });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404)
      SendError(res, 404, "no route " + req.method + " " + req.path);
    else if (res.status == 413)
      SendError(res, 413, "the request body is larger than the server accepts");
    else
      SendError(res, res.status, "HTTP error " + std::to_string(res.status));
  });
}

QueryServer::RouteHandler QueryServer::MapRoute(std::optional<size_t> name_group, MapHandler handler) {
  return [this, name_group, handler](const httplib::Request& req, httplib::Response& res) {
    try {
      std::shared_ptr<const ServedMap> served;
      if (name_group) {
        served = Find(req.matches[int(*name_group)].str());
        if (!served) return SendError(res, 404, "no map named '" + req.matches[int(*name_group)].str() + "'", "name");
      } else {
        const auto all = All();
        if (all.size() != 1) {
          return SendError(res, 404, "the server holds " + std::to_string(all.size()) + " maps: use /maps/<name>/...");
        }
        served = all.front();
      }
      handler(*served, req, res);
    } catch (const BadRequest& e) {
      SendError(res, 400, e.message, e.field);
    } catch (const json::exception& e) {
      SendError(res, 400, std::string("the request body is not valid JSON: ") + e.what());
    } catch (const Error& e) {
      SendError(res, 400, e.what());
    } catch (const std::exception& e) {
      SendError(res, 500, e.what());
    }
  };
}

void QueryServer::InstallRoutes() {
  httplib::Server& s = *http_;
  ConfigureTransport(s, options_);
  InstallGuards();
  const MapHandler query = [this](const ServedMap& served, const httplib::Request& req, httplib::Response& res) {
    SendJson(res, 200, Query(served, ParseRequestBody(req.body)));
  };
  s.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(MapPageHtml(), "text/html; charset=utf-8");
  });
  s.Get("/health", [this](const httplib::Request&, httplib::Response& res) {
    SendJson(res, 200, {{"status", "ok"}, {"version", kVersion}, {"maps", All().size()}});
  });
  s.Get("/maps", [this](const httplib::Request&, httplib::Response& res) {
    ojson maps = ojson::array();
    for (const auto& served : All()) {
      maps.push_back({{"name", served->name},
                      {"rooms", served->map.rooms.size()},
                      {"floors", served->map.layout.floors.size()},
                      {"typing", served->map.Typing()},
                      {"encoder", served->map.encoder.identity},
                      {"calibration", served->calibration_path},
                      {"source", served->map.source}});
    }
    SendJson(res, 200, {{"maps", maps}});
  });
  s.Get(R"(/maps/([^/]+)/rooms)", MapRoute(1, SendRooms));
  s.Get("/rooms", MapRoute(std::nullopt, SendRooms));
  s.Post(R"(/maps/([^/]+)/query)", MapRoute(1, query));
  s.Post("/query", MapRoute(std::nullopt, query));
  s.Get(R"(/maps/([^/]+)/floors/(-?\d+)/overlay\.png)", MapRoute(1, SendOverlay));
  s.Get(R"(/maps/([^/]+)/rooms/(\d+)/views/(\d+)\.png)", MapRoute(1, SendView));
  s.Post(R"(/maps/([^/]+)/reload)", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1].str();
    if (!Find(name)) return SendError(res, 404, "no map named '" + name + "'", "name");
    try {
      Reload(name);
    } catch (const std::exception& e) {
      Log(LogLevel::kWarning, "map ", name, " kept its old version: ", e.what());
      return SendError(res, 500, std::string("the map could not be reloaded, the old one stays: ") + e.what());
    }
    const auto served = Find(name);
    SendJson(res, 200, {{"name", name}, {"reloaded", true}, {"rooms", served->map.rooms.size()}});
  });
}

int QueryServer::BindToPort() {
  // httplib's own socket options set SO_REUSEPORT, with which a second server
  // on the same port starts without an error and takes half the connections;
  // SO_REUSEADDR only allows a restart while old connections linger.
  int listen_socket = -1;
  http_->set_socket_options([&listen_socket](socket_t sock) {
    const int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    listen_socket = sock;  // the last socket made is the one that binds
  });
  int port = options_.port;
  if (port == 0) {
    port = http_->bind_to_any_port(options_.host);
    Require(port > 0, "serve: cannot bind " + options_.host);
  } else {
    Require(http_->bind_to_port(options_.host, port),
            "serve: cannot bind " + options_.host + ":" + std::to_string(port) + " (in use, or not an address here)");
  }
  // httplib listens with a backlog of 5: when many clients connect at once,
  // the kernel drops the other SYNs and the clients retry a second later. A
  // second listen() on the bound socket sets the backlog the kernel allows.
  if (listen_socket >= 0) ::listen(listen_socket, SOMAXCONN);
  return port;
}

void QueryServer::Listen() { http_->listen_after_bind(); }
void QueryServer::Stop() { http_->stop(); }
bool QueryServer::IsRunning() const { return http_->is_running(); }

}  // namespace openplace
