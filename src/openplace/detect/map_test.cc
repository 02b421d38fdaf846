#include "openplace/detect/map.h"

#include <gtest/gtest.h>

#include "openplace/testing/wordnet.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "openplace/detect/instructions.h"
#include "openplace/encode/lexical_encoder.h"
#include "openplace/synth/synth.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

using testing_util::HaveWordNet;

const synth::SynthResult& Scene() {
  static const synth::SynthResult scene = [] {
    synth::SynthOptions o;
    o.seed = 12;
    o.plan.rooms_per_floor = 6;
    o.sampling.target_points = 400000;
    return synth::Synthesize(o);
  }();
  return scene;
}

BuildOptions SmallBuild() {
  BuildOptions o;
  o.snap.cameras.views = 6;
  o.snap.cameras.width = o.snap.cameras.height = 96;
  return o;
}

TEST(Goal, KeepsClearOfWallsAndFurniture) {
  const Polygon2 room = RectPolygon(0, 0, 4, 3);
  std::vector<Eigen::Vector3f> obstacles;
  // A table in the middle (0.5 m high) and a lamp shade above 1.8 m (ignored).
  for (float x = 1.5f; x <= 2.5f; x += 0.02f) {
    for (float y = 1.0f; y <= 2.0f; y += 0.02f) obstacles.emplace_back(x, y, 0.5f);
  }
  obstacles.emplace_back(0.5f, 0.5f, 2.2f);
  const Goal goal = FindGoal(room, obstacles, 0.0);
  EXPECT_TRUE(PointInPolygon(room, goal.position));
  EXPECT_GE(goal.clearance_m, 0.4);
  EXPECT_FALSE(goal.position.x() > 1.45 && goal.position.x() < 2.55 && goal.position.y() > 0.95 &&
               goal.position.y() < 2.05);
  EXPECT_GE(DistanceToBoundary(room, goal.position), goal.clearance_m - 0.06);
}

TEST(Map, BuildWriteReadRoundTrip) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const LexicalEncoder encoder;
  const BuildingMap map = BuildMap(Scene().cloud, Scene().truth, encoder, SmallBuild());
  ASSERT_EQ(map.rooms.size(), Scene().truth.rooms.size());
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    const MapRoom& room = map.rooms[i];
    EXPECT_EQ(room.embedding.views, 6);
    EXPECT_TRUE(room.embedding.informative());
    EXPECT_EQ(room.embedding.representatives.rows(), 3);
    double total = 0;
    for (const double p : room.type_probabilities) total += p;
    EXPECT_NEAR(total, 1, 1e-9);
    EXPECT_FALSE(map.layout.rooms[i].type.empty());
    EXPECT_TRUE(PointInPolygon(map.layout.rooms[i].polygon, room.goal));
  }
  const fs::path dir = testing_util::ScratchDir();
  WriteMapFiles(dir, map);
  const BuildingMap back = ReadMap(dir);
  EXPECT_EQ(back.encoder.identity, encoder.Identity());
  EXPECT_EQ(back.vocabulary.types, map.vocabulary.types);
  ASSERT_EQ(back.rooms.size(), map.rooms.size());
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    EXPECT_EQ((back.rooms[i].embedding.representatives - map.rooms[i].embedding.representatives).norm(), 0);
    EXPECT_EQ(back.layout.rooms[i].type, map.layout.rooms[i].type);
    EXPECT_NEAR((back.rooms[i].goal - map.rooms[i].goal).norm(), 0, 1e-3);
  }
  // Scores from the read map equal those of the built one.
  const EmbeddingMatrix text = encoder.EncodeTexts({"I need to use the toilet"});
  const auto a = RoomSimilarities(map, text.row(0).transpose());
  const auto b = RoomSimilarities(back, text.row(0).transpose());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-6);
  // The toilet instruction picks the bathroom.
  const size_t best = size_t(std::max_element(a.begin(), a.end()) - a.begin());
  EXPECT_EQ(Scene().truth.FindRoom(map.layout.rooms[best].id)->type, "bathroom");
}

TEST(Map, DamagedMapsAreFileErrors) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const LexicalEncoder encoder;
  BuildOptions options = SmallBuild();
  options.snap.cameras.views = 2;
  const BuildingMap map = BuildMap(Scene().cloud, Scene().truth, encoder, options);
  const fs::path dir = testing_util::ScratchDir();
  WriteMapFiles(dir, map);
  const std::string bytes = ReadFileToString(dir / "embeddings.bin");
  testing_util::WriteBytes(dir / "embeddings.bin", bytes.substr(0, bytes.size() - 4));
  testing_util::ExpectFileError([&] { ReadMap(dir); }, "embeddings.bin");
  // A NaN in the embeddings, row ranges that would wrap around, a row count that would overflow the size check.
  std::string nan_bytes = bytes;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan_bytes.data(), &nan, 4);
  testing_util::WriteBytes(dir / "embeddings.bin", nan_bytes);
  testing_util::ExpectFileError([&] { ReadMap(dir); }, "not finite");
  testing_util::WriteBytes(dir / "embeddings.bin", bytes);
  const std::string json_text = ReadFileToString(dir / "map.json");
  auto doc = nlohmann::json::parse(json_text);
  doc["rooms"][0]["embedding"] = {{"row", std::numeric_limits<size_t>::max()}, {"rows", 1}};
  testing_util::WriteBytes(dir / "map.json", doc.dump());
  testing_util::ExpectFileError([&] { ReadMap(dir); }, "embedding rows out of range");
  doc = nlohmann::json::parse(json_text);
  doc["embeddings"]["rows"] = size_t(1) << 62;
  testing_util::WriteBytes(dir / "map.json", doc.dump());
  testing_util::ExpectFileError([&] { ReadMap(dir); }, "embeddings.bin");
  testing_util::WriteBytes(dir / "map.json", json_text);
  EXPECT_NO_THROW(ReadMap(dir));
  testing_util::WriteBytes(dir / "map.json", "{\"format\": \"something else\"}");
  testing_util::ExpectFileError([&] { ReadMap(dir); }, "not an openplace map");
  testing_util::ExpectFileError([&] { ReadMap(dir / "nope"); }, "not a map directory");
}

TEST(Map, BuildMapDirectoryReplacesAtomically) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const LexicalEncoder encoder;
  const fs::path dir = testing_util::ScratchDir() / "map";
  fs::create_directories(dir);
  testing_util::WriteBytes(dir / "old.txt", "a user's file");
  BuildOptions options = SmallBuild();
  options.snap.cameras.views = 2;
  // A folder that is not an earlier map is refused and left as it was.
  testing_util::ExpectFileError([&] { BuildMapDirectory(Scene().cloud, Scene().truth, encoder, options, dir); },
                                "not an earlier output");
  EXPECT_TRUE(fs::exists(dir / "old.txt"));
  testing_util::WriteBytes(dir / "map.json", "an older map");
  BuildMapDirectory(Scene().cloud, Scene().truth, encoder, options, dir);
  EXPECT_FALSE(fs::exists(dir / "old.txt"));
  EXPECT_TRUE(fs::exists(dir / "map.json"));
  EXPECT_TRUE(fs::exists(dir / "snapshots" / "room1_view1.png"));
  // A failing build leaves the existing map as it was and no temporary directory.
  options.kmeans.k = 0;
  EXPECT_THROW(BuildMapDirectory(Scene().cloud, Scene().truth, encoder, options, dir), Error);
  EXPECT_TRUE(fs::exists(dir / "map.json"));
  for (const auto& entry : fs::directory_iterator(dir.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST(Map, UnlabelledCloudsGiveUninformativeRoomsAndSayIt) {
  if (!HaveWordNet()) GTEST_SKIP() << "no WordNet";
  PointCloud cloud = Scene().cloud;
  cloud.labels.clear();
  cloud.class_names.clear();
  BuildOptions options = SmallBuild();
  options.snap.cameras.views = 2;
  const BuildingMap map = BuildMap(cloud, Scene().truth, LexicalEncoder(), options);
  for (const MapRoom& room : map.rooms) EXPECT_FALSE(room.embedding.informative());
  for (const RoomInfo& room : map.layout.rooms) EXPECT_TRUE(room.type.empty());
  bool said = false;
  for (const auto& note : map.notes) said = said || note.find("no per-point labels") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(Instructions, TheBankCoversEightTypesWithTwentyEach) {
  const auto bank = ReadInstructions(fs::path(OPENPLACE_SOURCE_DIR) / "data" / "instructions");
  std::map<std::string, int> per_type;
  int multi = 0;
  for (const auto& i : bank) {
    ASSERT_FALSE(i.room_types.empty()) << i.source;
    for (const auto& t : i.room_types) {
      EXPECT_NE(std::find(DefaultRoomTypes().begin(), DefaultRoomTypes().end(), t), DefaultRoomTypes().end())
          << i.source;
    }
    ++per_type[i.room_types.front()];
    multi += i.room_types.size() > 1;
  }
  int covered = 0;
  for (const auto& [type, n] : per_type) covered += n >= 20;
  EXPECT_GE(covered, 8);
  EXPECT_GT(multi, 10);
}

TEST(Instructions, BadLinesNameTheFileAndLine) {
  const fs::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "a.jsonl",
                           "{\"instruction\": \"eat\", \"room_types\": [\"kitchen\"]}\n\n# note\n{\"room\": 1}\n");
  testing_util::ExpectFileError([&] { ReadInstructions(dir / "a.jsonl"); }, "a.jsonl:4");
  testing_util::WriteBytes(dir / "b.jsonl", "{\"instruction\": \"  \"}\n");
  testing_util::ExpectFileError([&] { ReadInstructions(dir / "b.jsonl"); }, "empty instruction");
  testing_util::ExpectFileError([&] { ReadInstructions(dir / "c.jsonl"); }, "no such file");
}

}  // namespace
}  // namespace openplace
