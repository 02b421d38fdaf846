#include "openplace/serve/server.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <set>
#include <thread>

#include "openplace/geometry/polygon.h"
#include "openplace/select/query_json.h"
#include "openplace/testing/samples.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
constexpr int kDim = 8;

// Embeds a text on axis (first letter - 'a') % kDim: enough to aim an
// instruction at a room of the map below, whose room r sits on axis r.
class AxisEncoder final : public Encoder {
 public:
  std::string Name() const override { return "test"; }
  std::string Identity() const override { return "test/axes"; }
  int Dimension() const override { return kDim; }
  double DefaultLogitScale() const override { return 20; }
  EmbeddingMatrix EncodeViews(const std::vector<const View*>& views) const override {
    return EmbeddingMatrix::Zero(Eigen::Index(views.size()), kDim);
  }
  EmbeddingMatrix EncodeTexts(const std::vector<std::string>& texts) const override {
    EmbeddingMatrix m = EmbeddingMatrix::Zero(Eigen::Index(texts.size()), kDim);
    for (size_t i = 0; i < texts.size(); ++i) {
      const unsigned char c = texts[i].empty() ? 'a' : static_cast<unsigned char>(texts[i][0]);
      m(Eigen::Index(i), (c >= 'a' ? c - 'a' : c) % kDim) = 1;
    }
    calls += int(texts.size());
    return m;
  }
  mutable std::atomic<int> calls{0};
};

// A map of `rooms` 4 x 4 m rooms in a row on one floor, room r on axis r.
void WriteTestMap(const fs::path& dir, int rooms) {
  BuildingMap map;
  map.encoder = {"test", "test/axes", kDim, 20.0, {}};
  map.vocabulary.types = {"kitchen", "bedroom"};
  map.posterior_types = map.vocabulary.types;
  map.layout.floors.push_back({0, 0.0, 2.7, {}});
  for (int r = 0; r < rooms; ++r) {
    map.layout.rooms.push_back(
        {r + 1, 0, r % 2 ? "bedroom" : "kitchen", {}, RectPolygon(4.0 * r, 0, 4.0 * r + 4, 4), {}});
    MapRoom room;
    room.embedding.room_id = r + 1;
    room.embedding.representatives = EmbeddingMatrix::Zero(1, kDim);
    room.embedding.representatives(0, r % kDim) = 1;
    room.embedding.views = room.embedding.informative_views = 1;
    room.view_probabilities = r % 2 ? std::vector<double>{0.2, 0.8} : std::vector<double>{0.8, 0.2};
    room.type_probabilities = room.view_probabilities;
    room.goal = Vec2(4.0 * r + 2, 2);
    map.rooms.push_back(room);
  }
  PrepareForQueries(map);
  fs::create_directories(dir);
  WriteMapFiles(dir, map);
}

// A calibration of conformal scores from a known model.
Calibration TestCalibration() {
  return Calibrate(testing_util::KnownModelSamples(800, 40, 6, 3), {"test", "test/axes", kDim, 20.0, {}}, {});
}

struct Fixture {
  fs::path dir;
  std::shared_ptr<AxisEncoder> encoder = std::make_shared<AxisEncoder>();
  Calibration calibration = TestCalibration();
  MapLoader Loader() {
    MapLoader loader;
    auto e = encoder;
    loader.encoder = [e](const BuildingMap&) { return e; };
    auto c = calibration;
    loader.calibration = [c](const BuildingMap&) {
      return std::make_optional(std::make_pair(c, std::string("test.json")));
    };
    return loader;
  }
};

// Starts `server` on a free loopback port; stops and joins on destruction.
class Running {
 public:
  explicit Running(QueryServer& server)
      : server_(server), port_(server.BindToPort()), thread_([&] { server_.Listen(); }) {
    for (int i = 0; i < 200 && !server_.IsRunning(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ~Running() {
    server_.Stop();
    thread_.join();
  }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(10, 0);
    return c;
  }

 private:
  QueryServer& server_;
  int port_;
  std::thread thread_;
};

ServeOptions LoopbackAnyPort() {
  ServeOptions o;
  o.port = 0;
  o.threads = 4;
  return o;
}

TEST(Serve, AnswersQueriesAsTheLibraryDoesAndListsRooms) {
  Fixture f;
  f.dir = testing_util::ScratchDir() / "home";
  WriteTestMap(f.dir, 5);
  QueryServer server({f.dir}, f.Loader(), LoopbackAnyPort());
  Running running(server);
  httplib::Client c = running.Client();

  const auto health = c.Get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(json::parse(health->body)["maps"], 1);
  const auto maps = json::parse(c.Get("/maps")->body);
  EXPECT_EQ(maps["maps"][0]["name"], "home");
  EXPECT_EQ(maps["maps"][0]["rooms"], 5);

  // The answer is the library's, byte for byte: "c..." aims at axis 2, room 3.
  const std::string body = R"({"instruction": "cook something", "alpha": 0.2, "coverage": "any"})";
  const auto named = c.Post("/maps/home/query", body, "application/json");
  ASSERT_TRUE(named);
  ASSERT_EQ(named->status, 200) << named->body;
  const auto answer = json::parse(named->body);
  EXPECT_EQ(answer["rooms"][0]["id"], 3);
  EXPECT_EQ(answer["coverage"], "any");
  EXPECT_DOUBLE_EQ(answer["alpha"].get<double>(), 0.2);
  BuildingMap map = ReadMap(f.dir);
  QueryOptions q;
  q.alpha = 0.2;
  const QueryResult direct = Query(map, *f.encoder, &f.calibration, "cook something", q);
  EXPECT_EQ(named->body, QueryResultJson(direct, "test.json").dump());
  // Another confidence, as query --confidence gives it.
  const auto sure = c.Post("/maps/home/query", R"({"instruction": "cook something", "alpha": 0.2, "confidence": 0.99})",
                           "application/json");
  ASSERT_EQ(sure->status, 200) << sure->body;
  q.confidence = 0.99;
  EXPECT_EQ(sure->body,
            QueryResultJson(Query(map, *f.encoder, &f.calibration, "cook something", q), "test.json").dump());
  EXPECT_DOUBLE_EQ(json::parse(sure->body)["confidence"].get<double>(), 0.99);
  EXPECT_GE(json::parse(sure->body)["q_hat"].get<double>(), answer["q_hat"].get<double>());
  // With one map the name may be left out.
  const auto unnamed = c.Post("/query", body, "application/json");
  ASSERT_TRUE(unnamed);
  EXPECT_EQ(unnamed->body, named->body);

  // Rooms, as JSON and as GeoJSON (closed rings, per floor).
  const auto rooms = json::parse(c.Get("/maps/home/rooms")->body);
  ASSERT_EQ(rooms["rooms"].size(), 5u);
  EXPECT_EQ(rooms["rooms"][2]["id"], 3);
  EXPECT_DOUBLE_EQ(rooms["rooms"][2]["area_m2"].get<double>(), 16.0);
  EXPECT_EQ(rooms["rooms"][2]["polygon"].size(), 4u);
  const auto geo = c.Get("/maps/home/rooms?format=geojson&floor=0");
  ASSERT_EQ(geo->status, 200);
  EXPECT_EQ(geo->get_header_value("Content-Type"), "application/geo+json");
  const auto g = json::parse(geo->body);
  EXPECT_EQ(g["type"], "FeatureCollection");
  ASSERT_EQ(g["features"].size(), 5u);
  const auto& ring = g["features"][0]["geometry"]["coordinates"][0];
  EXPECT_EQ(ring.size(), 5u);
  EXPECT_EQ(ring.front(), ring.back());
  EXPECT_EQ(json::parse(c.Get("/maps/home/rooms?format=geojson&floor=3")->body)["features"].size(), 0u);
  EXPECT_EQ(c.Get("/maps/home/rooms?format=kml")->status, 400);
  EXPECT_EQ(c.Get("/maps/nowhere/rooms")->status, 404);
  EXPECT_EQ(c.Get("/maps/home/floors/0/overlay.png")->status, 404);  // this map has none
  const auto page = c.Get("/");
  ASSERT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("/maps/"), std::string::npos);
  // Every listed route is one the server answers (whatever the answer).
  for (const Route& route : QueryServer::Routes()) {
    std::string path = route.path;
    for (const auto& [param, value] :
         {std::pair<std::string, std::string>{"{name}", "home"}, {"{floor}", "0"}, {"{id}", "1"}, {"{view}", "0"}}) {
      if (const size_t at = path.find(param); at != std::string::npos) path.replace(at, param.size(), value);
    }
    const auto r = route.method == "GET" ? c.Get(path.c_str())
                                         : c.Post(path.c_str(), R"({"instruction": "bed"})", "application/json");
    ASSERT_TRUE(r) << route.method << " " << path;
    EXPECT_EQ(r->body.find("no route"), std::string::npos) << route.method << " " << path << ": " << r->body;
  }
  EXPECT_NE(c.Get("/nothing")->body.find("no route"), std::string::npos);
  // Path numbers past any integer are the client's error, not the server's.
  const auto huge = c.Get("/maps/home/rooms/99999999999999999999999/views/0.png");
  EXPECT_EQ(huge->status, 400) << huge->body;
  EXPECT_EQ(json::parse(huge->body)["field"], "id");
  EXPECT_EQ(c.Get("/maps/home/floors/99999999999999999999999/overlay.png")->status, 400);
}

TEST(Serve, BadRequestsGetAStatusAndNameTheField) {
  Fixture f;
  f.dir = testing_util::ScratchDir() / "flat";
  WriteTestMap(f.dir, 3);
  QueryServer server({f.dir}, f.Loader(), LoopbackAnyPort());
  Running running(server);
  httplib::Client c = running.Client();
  const auto expect = [&](const std::string& body, int status, const std::string& field) {
    const auto r = c.Post("/maps/flat/query", body, "application/json");
    ASSERT_TRUE(r) << body;
    EXPECT_EQ(r->status, status) << body << " -> " << r->body;
    const auto j = json::parse(r->body);
    EXPECT_TRUE(j.contains("error")) << r->body;
    if (!field.empty()) {
      EXPECT_EQ(j.value("field", ""), field) << body << " -> " << r->body;
    }
  };
  expect(R"({"instruction": "sleep", "colour": "red"})", 400, "colour");
  expect(R"({"instruction": 7})", 400, "instruction");
  expect(R"({})", 400, "instruction");
  expect(R"({"instruction": "   "})", 400, "instruction");
  expect(R"({"instruction": "sleep", "alpha": 1.5})", 400, "alpha");
  expect(R"({"instruction": "sleep", "alpha": 0})", 400, "alpha");
  expect(R"({"instruction": "sleep", "alpha": "most"})", 400, "alpha");
  expect(R"({"instruction": "sleep", "method": "magic"})", 400, "method");
  expect(R"({"instruction": "sleep", "coverage": "some"})", 400, "coverage");
  expect(R"({"instruction": "sleep", "seed": -1})", 400, "seed");
  expect(R"({"instruction": "sleep", "confidence": 0.3})", 400, "confidence");
  expect(R"({"instruction": "sleep", "confidence": "high"})", 400, "confidence");
  expect(R"({"instruction": "sleep", "sets": "loose"})", 400, "sets");
  expect(R"({"instruction": "sleep", "sets": 1})", 400, "sets");
  expect(R"({"instruction": "sleep", "randomized": true, "sets": "tight"})", 400, "sets");
  expect(R"([1, 2])", 400, "");
  expect(R"({"instruction": "sleep")", 400, "");
  expect("{\"instruction\": \"caf\xC3\x28\"}", 400, "instruction");  // not UTF-8 (an invalid continuation byte)
  expect(R"({"instruction": ")" + std::string(1001, 'a') + R"("})", 400, "instruction");
  // 1,000 characters of UTF-8 are fine, even at two bytes each.
  std::string accented;
  for (int i = 0; i < 1000; ++i) accented += "\xC3\xA9";
  const auto ok = c.Post("/maps/flat/query", R"({"instruction": ")" + accented + R"("})", "application/json");
  EXPECT_EQ(ok->status, 200) << ok->body;
  // A body over 16 KiB is refused before it is parsed.
  const auto big =
      c.Post("/maps/flat/query", R"({"instruction": ")" + std::string(20000, 'a') + R"("})", "application/json");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  EXPECT_EQ(c.Post("/maps/other/query", R"({"instruction": "sleep"})", "application/json")->status, 404);
}

TEST(Serve, ATokenIsRequiredWhenSetAndOffLoopbackHosts) {
  ServeOptions open;
  open.host = "0.0.0.0";
  EXPECT_THROW(open.Check(), Error);
  open.insecure = true;
  EXPECT_NO_THROW(open.Check());
  open.insecure = false;
  open.token = "s3cret";
  EXPECT_NO_THROW(open.Check());
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abcd"));
  EXPECT_FALSE(ConstantTimeEquals("", "a"));

  Fixture f;
  f.dir = testing_util::ScratchDir() / "locked";
  WriteTestMap(f.dir, 3);
  ServeOptions o = LoopbackAnyPort();
  o.token = "s3cret";
  QueryServer server({f.dir}, f.Loader(), o);
  Running running(server);
  httplib::Client c = running.Client();
  const std::string body = R"({"instruction": "sleep"})";
  EXPECT_EQ(c.Post("/query", body, "application/json")->status, 401);
  EXPECT_EQ(c.Post("/query", httplib::Headers{{"Authorization", "Bearer wrong"}}, body, "application/json")->status,
            401);
  EXPECT_EQ(c.Post("/query", httplib::Headers{{"Authorization", "s3cret"}}, body, "application/json")->status, 401);
  EXPECT_EQ(c.Get("/maps")->status, 401);
  EXPECT_EQ(c.Post("/query", httplib::Headers{{"Authorization", "Bearer s3cret"}}, body, "application/json")->status,
            200);
  EXPECT_EQ(c.Get("/health")->status, 200);  // says nothing about the maps' contents
  EXPECT_EQ(c.Get("/")->status, 200);        // the page asks for the token
}

TEST(Serve, ReloadSwapsInARebuiltMapAndKeepsTheOldOneWhenTheNewIsBroken) {
  Fixture f;
  f.dir = testing_util::ScratchDir() / "changing";
  WriteTestMap(f.dir, 3);
  QueryServer server({f.dir}, f.Loader(), LoopbackAnyPort());
  Running running(server);
  httplib::Client c = running.Client();
  EXPECT_EQ(json::parse(c.Get("/rooms")->body)["rooms"].size(), 3u);
  WriteTestMap(f.dir, 6);
  const auto reloaded = c.Post("/maps/changing/reload", "", "application/json");
  ASSERT_EQ(reloaded->status, 200) << reloaded->body;
  EXPECT_EQ(json::parse(c.Get("/rooms")->body)["rooms"].size(), 6u);
  // A damaged map.json: the reload fails and the 6-room map keeps answering.
  testing_util::WriteBytes(f.dir / "map.json", "{ not json");
  const auto failed = c.Post("/maps/changing/reload", "", "application/json");
  EXPECT_EQ(failed->status, 500);
  EXPECT_NE(json::parse(failed->body)["error"].get<std::string>().find("map.json"), std::string::npos) << failed->body;
  EXPECT_EQ(json::parse(c.Get("/rooms")->body)["rooms"].size(), 6u);
  server.ReloadAll();  // logs a warning, keeps the map
  EXPECT_EQ(c.Post("/query", R"({"instruction": "bed"})", "application/json")->status, 200);
}

TEST(Serve, ConcurrentQueriesAllSucceedAndRepeatedInstructionsAreEmbeddedOnce) {
  Fixture f;
  f.dir = testing_util::ScratchDir() / "busy";
  WriteTestMap(f.dir, 8);
  QueryServer server({f.dir}, f.Loader(), LoopbackAnyPort());
  Running running(server);
  std::atomic<int> failures{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 6; ++t) {
    clients.emplace_back([&, t] {
      httplib::Client c = running.Client();
      for (int i = 0; i < 40; ++i) {
        const std::string instruction = std::string(1, char('a' + (t + i) % 4)) + " room";
        const auto r = c.Post("/query", json{{"instruction", instruction}}.dump(), "application/json");
        if (!r || r->status != 200) ++failures;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(failures.load(), 0);
  // Four distinct instructions: each embedded once (a race may embed one twice), the rest from the cache.
  EXPECT_LE(f.encoder->calls.load(), 8);
  EXPECT_EQ(server.text_cache().size(), 4u);
  EXPECT_GE(server.text_cache().hits(), 230u);
}

TEST(Serve, ASecondServerOnAPortInUseIsRefusedAndABurstOfConnectionsIsAccepted) {
  Fixture f;
  f.dir = testing_util::ScratchDir() / "home";
  WriteTestMap(f.dir, 3);
  ServeOptions options = LoopbackAnyPort();
  options.threads = 48;
  QueryServer first({f.dir}, f.Loader(), options);
  const int port = first.BindToPort();
  std::thread listening([&] { first.Listen(); });
  for (int i = 0; i < 200 && !first.IsRunning(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ServeOptions same = options;
  same.port = port;
  QueryServer second({f.dir}, f.Loader(), same);
  EXPECT_THROW(second.BindToPort(), Error);  // not silently sharing the port (SO_REUSEPORT)

  // 40 clients connecting at the same moment: with httplib's backlog of 5 the
  // kernel would drop SYNs beyond it, and those clients retry after a second.
  std::vector<std::thread> clients;
  std::atomic<int> ok{0};
  std::atomic<long> slowest_ms{0};
  for (int i = 0; i < 40; ++i) {
    clients.emplace_back([&] {
      const auto start = std::chrono::steady_clock::now();
      httplib::Client c("127.0.0.1", port);
      c.set_connection_timeout(5, 0);
      const auto r = c.Get("/health");
      if (r && r->status == 200) ++ok;
      const long ms =
          long(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count());
      long seen = slowest_ms.load();
      while (ms > seen && !slowest_ms.compare_exchange_weak(seen, ms)) {
      }
    });
  }
  for (auto& t : clients) t.join();
  first.Stop();
  listening.join();
  EXPECT_EQ(ok.load(), 40);
  // A dropped SYN costs the kernel's 1 s retransmission; well under that, all were accepted at once.
  // Not under ThreadSanitizer: it slows the accepting thread several times over, and with other tests
  // sharing the cores a slow accept cannot be told from a retry (1,010 ms seen once in 4 runs).
#if !defined(__SANITIZE_THREAD__)
  EXPECT_LT(slowest_ms.load(), 900) << "some connections waited for a SYN retry";
#endif
}

TEST(Serve, TheComputeGateAdmitsInArrivalOrderAndNoMoreThanItsSlots) {
  // Arrival order: each thread queues only after the one before it is queued.
  FifoGate gate(1);
  gate.Enter();
  std::vector<int> order;
  std::mutex order_mutex;
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i) {
    threads.emplace_back([&, i] {
      FifoGate::Hold hold(gate);
      std::lock_guard<std::mutex> lock(order_mutex);
      order.push_back(i);
    });
    while (gate.waiting() != size_t(i) + 1) std::this_thread::yield();
  }
  gate.Leave();
  for (auto& t : threads) t.join();
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(gate.waiting(), 0u);

  // Never more than the slots inside at once, and everyone gets in.
  FifoGate two(2);
  std::atomic<int> inside{0}, most{0}, entries{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 8; ++w) {
    workers.emplace_back([&] {
      for (int k = 0; k < 200; ++k) {
        FifoGate::Hold hold(two);
        const int now = ++inside;
        int seen = most.load();
        while (now > seen && !most.compare_exchange_weak(seen, now)) {
        }
        ++entries;
        --inside;
      }
    });
  }
  for (auto& t : workers) t.join();
  EXPECT_LE(most.load(), 2);
  EXPECT_EQ(entries.load(), 8 * 200);
}

TEST(Serve, TheTextCacheForgetsTheLeastRecentlyUsed) {
  TextCache cache(2);
  cache.Insert("a", Eigen::VectorXf::Constant(2, 1));
  cache.Insert("b", Eigen::VectorXf::Constant(2, 2));
  ASSERT_TRUE(cache.Find("a"));  // a is now the most recent
  cache.Insert("c", Eigen::VectorXf::Constant(2, 3));
  EXPECT_TRUE(cache.Find("a"));
  EXPECT_FALSE(cache.Find("b"));
  EXPECT_EQ((*cache.Find("c"))[0], 3);
  EXPECT_EQ(cache.size(), 2u);
}

TEST(Serve, TheOpenApiFileDescribesExactlyTheRoutesTheServerHas) {
  const auto doc = json::parse(ReadFileToString(fs::path(OPENPLACE_SOURCE_DIR) / "docs" / "openapi.json"));
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  std::set<std::pair<std::string, std::string>> documented, served;
  for (const auto& [path, item] : doc["paths"].items()) {
    for (const auto& [method, operation] : item.items()) {
      std::string upper = method;
      for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
      documented.insert({upper, path});
      EXPECT_TRUE(operation.contains("responses")) << method << " " << path;
    }
  }
  for (const Route& r : QueryServer::Routes()) served.insert({r.method, r.path});
  EXPECT_EQ(documented, served);
}

TEST(Serve, TwoMapsWithOneNameAreRefused) {
  Fixture f;
  const fs::path root = testing_util::ScratchDir();
  const fs::path a = root / "x" / "same", b = root / "y" / "same";
  WriteTestMap(a, 2);
  WriteTestMap(b, 2);
  EXPECT_THROW(QueryServer({a, b}, f.Loader(), LoopbackAnyPort()), Error);
}

}  // namespace
}  // namespace openplace
