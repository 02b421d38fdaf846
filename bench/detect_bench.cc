// Detection benchmark (issue 5), printed as markdown tables.
//   openplace_detect_bench quality [--buildings N] [--segmented] [--instructions DIR]
//       N seeded synthetic buildings; maps built with the lexical encoder on
//       the truth rooms (or on segmented rooms with --segmented); room-type
//       classification (P, R, weighted F1, mAP, as the paper's Table 2) and,
//       for the instruction bank, the fraction of instructions whose
//       top-scored room is of a right type, per room type.
//   openplace_detect_bench speed [--points N]
//       splatting throughput (points per second per core), the time to snap
//       every room of an N-point 2-floor building against the time to read
//       it from PLY, and text encoding speed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "openplace/detect/instructions.h"
#include "openplace/detect/map.h"
#include "openplace/encode/lexical_encoder.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/io/ply.h"
#include "openplace/io/read.h"
#include "openplace/synth/synth.h"
#include "openplace/util/error.h"
#include "openplace/util/parallel.h"

namespace fs = std::filesystem;
using namespace openplace;

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

synth::SynthResult Building(int b, uint64_t points_per_room = 60000) {
  synth::SynthOptions o;
  o.seed = 2000 + b;
  o.plan.floors = 1;
  o.plan.rooms_per_floor = 6 + (b * 5) % 13;
  o.sampling.mode = synth::SamplingMode::kScanner;
  o.sampling.target_points = uint64_t(o.plan.rooms_per_floor) * points_per_room;
  return synth::Synthesize(o);
}

LexicalEncoderOptions g_lexical;  // --opt name=value overrides, for tuning
bool g_center_rooms = BuildOptions{}.center_rooms;
bool g_center_types = BuildOptions{}.center_types;

void SetOption(const std::string& kv) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos) throw Error("--opt wants name=value");
  const std::string k = kv.substr(0, eq);
  const double v = std::atof(kv.c_str() + eq + 1);
  auto& o = g_lexical;
  if (k == "dimension")
    o.dimension = int(v);
  else if (k == "hypernym_depth")
    o.hypernym_depth = int(v);
  else if (k == "hypernym_decay")
    o.hypernym_decay = v;
  else if (k == "relation_weight")
    o.relation_weight = v;
  else if (k == "gloss_weight")
    o.gloss_weight = v;
  else if (k == "gloss_hypernym_depth")
    o.gloss_hypernym_depth = int(v);
  else if (k == "mention_weight")
    o.mention_weight = v;
  else if (k == "mention_hypernym_depth")
    o.mention_hypernym_depth = int(v);
  else if (k == "sense_rank_decay")
    o.sense_rank_decay = v;
  else if (k == "frequency_weighting")
    o.frequency_weighting = v != 0;
  else if (k == "specificity_weighting")
    o.specificity_weighting = v != 0;
  else if (k == "view_share_exponent")
    o.view_share_exponent = v;
  else if (k == "structural_weight")
    o.structural_weight = v;
  else if (k == "logit_scale")
    o.logit_scale = v;
  else if (k == "center_rooms")
    g_center_rooms = v != 0;
  else if (k == "center_types")
    g_center_types = v != 0;
  else
    throw Error("unknown option " + k);
}

int Quality(int buildings, bool segmented, const fs::path& instructions_path) {
  const LexicalEncoder encoder(g_lexical);
  const std::vector<Instruction> bank = ReadInstructions(instructions_path);
  const std::vector<std::string> types = DefaultRoomTypes();
  std::vector<ClassifyItem> items;
  // Instruction top-1: per primary type (the bank file's type), hits / trials.
  std::map<std::string, std::pair<int, int>> top1;
  std::map<std::string, std::map<std::string, int>> wrong;
  std::map<std::string, double>
      chance;  // expected top-1 of a random room  // bank file -> wrongly chosen type -> count
  const EmbeddingMatrix texts = [&] {
    std::vector<std::string> t;
    for (const auto& i : bank) t.push_back(i.text);
    return encoder.EncodeTexts(t);
  }();
  double build_seconds = 0;
  int rooms = 0;
  for (int b = 1; b <= buildings; ++b) {
    const synth::SynthResult scene = Building(b);
    BuildOptions options;
    options.write_snapshots = false;
    options.center_rooms = g_center_rooms;
    options.center_types = g_center_types;
    const auto t0 = std::chrono::steady_clock::now();
    const BuildingMap map =
        BuildMap(scene.cloud, segmented ? std::nullopt : std::optional(scene.truth), encoder, options);
    build_seconds += Seconds(t0);
    rooms += int(map.layout.rooms.size());
    for (auto& item : MapClassificationItems(map, scene.truth, types, nullptr)) items.push_back(std::move(item));
    // The type of each map room: its matched truth room's.
    std::map<int, std::string> truth_type;
    for (const RoomMatch& m : MatchRooms(map.layout, scene.truth))
      truth_type[m.pred_id] = scene.truth.FindRoom(m.truth_id)->type;
    std::vector<std::string> present;
    for (const auto& r : scene.truth.rooms) present.push_back(r.type);
    for (size_t q = 0; q < bank.size(); ++q) {
      const auto& ins = bank[q];
      bool any = false;
      for (const auto& t : ins.room_types) any = any || std::find(present.begin(), present.end(), t) != present.end();
      if (!any) continue;  // no right room in this building
      const std::vector<double> sim = RoomSimilarities(map, texts.row(Eigen::Index(q)).transpose());
      const size_t best = size_t(std::max_element(sim.begin(), sim.end()) - sim.begin());
      const auto it = truth_type.find(map.layout.rooms[best].id);
      const bool hit = it != truth_type.end() &&
                       std::find(ins.room_types.begin(), ins.room_types.end(), it->second) != ins.room_types.end();
      const std::string key = fs::path(ins.source.substr(0, ins.source.rfind(':'))).stem().string();
      top1[key].first += hit;
      top1[key].second += 1;
      int right = 0;
      for (const auto& r : map.layout.rooms) {
        const auto tt = truth_type.find(r.id);
        right += tt != truth_type.end() &&
                 std::find(ins.room_types.begin(), ins.room_types.end(), tt->second) != ins.room_types.end();
      }
      chance[key] += double(right) / double(map.layout.rooms.size());
      if (!hit) ++wrong[key][it == truth_type.end() ? "(unmatched)" : it->second];
    }
  }
  const ClassifyMetrics m = EvaluateClassification(types, items);
  std::printf("\n### Room-type classification, %d synthetic buildings, %s rooms, lexical encoder\n\n", buildings,
              segmented ? "segmented" : "truth");
  std::printf("| type | support | P | R | F1 | AP |\n|---|---|---|---|---|---|\n");
  for (const auto& t : m.per_type)
    std::printf("| %s | %d | %.3f | %.3f | %.3f | %.3f |\n", t.type.c_str(), t.support, t.precision, t.recall, t.f1,
                t.ap);
  std::printf("| **weighted** | %d | %.3f | %.3f | %.3f | mAP %.3f |\n", m.rooms, m.precision, m.recall, m.f1, m.map);
  std::printf("\naccuracy %.3f over %d matched rooms (%d map rooms); build %.2f s per building\n", m.accuracy, m.rooms,
              rooms, build_seconds / buildings);
  std::printf("\nconfusion (rows truth, columns predicted):\n\n| truth \\ pred |");
  for (const auto& t : types) std::printf(" %.6s |", t.c_str());
  std::printf("\n|---|");
  for (size_t i = 0; i < types.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (size_t r = 0; r < m.confusion.size(); ++r) {
    std::printf("| %s |", r < types.size() ? types[r].c_str() : "(other)");
    for (const int c : m.confusion[r]) std::printf(" %d |", c);
    std::printf("\n");
  }
  std::printf(
      "\n### Instructions whose top-scored room is of a right type\n\n| bank file | instructions x buildings | top-1 "
      "right | random room | most frequent wrong pick |\n|---|---|---|---|---|\n");
  int hits = 0, trials = 0;
  double chance_total = 0;
  for (const auto& [key, v] : top1) {
    std::string worst = "-";
    int worst_n = 0;
    for (const auto& [t, n] : wrong[key]) {
      if (n > worst_n) worst = t + " (" + std::to_string(n) + ")", worst_n = n;
    }
    std::printf("| %s | %d | %.3f | %.3f | %s |\n", key.c_str(), v.second, v.second ? double(v.first) / v.second : 0.0,
                v.second ? chance[key] / v.second : 0.0, worst.c_str());
    chance_total += chance[key];
    hits += v.first;
    trials += v.second;
  }
  std::printf("| **all** | %d | %.3f | %.3f | |\n", trials, trials ? double(hits) / trials : 0.0,
              trials ? chance_total / trials : 0.0);
  return 0;
}

int Speed(uint64_t points) {
  std::printf("\n### Snap speed\n\n");
  // 1. Splatting throughput on one large room, one thread.
  {
    const synth::SynthResult scene = Building(3, 400000);
    const RoomInfo& room = scene.truth.rooms.front();
    RoomPointIndex index(scene.cloud, scene.truth, 0.3, 0.15);
    const RenderPoints pts = index.Gather(room);
    CameraPlacementOptions cam;
    const FloorInfo* floor = scene.truth.FindFloor(room.floor);
    const RoomCameras cameras = PlaceCameras(room.polygon, floor->z_floor, floor->z_ceiling, {}, cam);
    const double spacing = EstimatePointSpacing(pts.positions);
    RenderOptions ro;
    const auto t0 = std::chrono::steady_clock::now();
    size_t covered = 0;
    int reps = 0;
    while (Seconds(t0) < 2.0) {
      for (const auto& c : cameras.cameras) {
        const View v = RenderView(pts, c, ro, spacing);
        covered += v.depth_m[v.depth_m.size() / 2] > 0;
      }
      ++reps;
    }
    const double s = Seconds(t0);
    const double rate = double(pts.size()) * cameras.cameras.size() * reps / s;
    std::printf("| measure | value |\n|---|---|\n");
    std::printf("| splatting, 1 thread, %zu-point room, 336x336 | %.1f M points/s per core |\n", pts.size(),
                rate / 1e6);
  }
  // 2. A whole building: snap every room versus reading the PLY.
  synth::SynthOptions o;
  o.seed = 77;
  o.plan.floors = 2;
  o.plan.rooms_per_floor = 14;
  o.sampling.target_points = points;
  const synth::SynthResult scene = synth::Synthesize(o);
  const fs::path dir = fs::temp_directory_path() / "openplace_detect_bench";
  fs::create_directories(dir);
  WritePly(dir / "scan.ply", scene.cloud, PlyWriteOptions{});
  auto t0 = std::chrono::steady_clock::now();
  const PointCloud cloud = ReadPointCloud(dir / "scan.ply", ReadOptions{});
  const double read_s = Seconds(t0);
  SnapOptions so;
  t0 = std::chrono::steady_clock::now();
  size_t views = 0, rendered = 0;
  SnapRooms(cloud, scene.truth, so, [&](RoomSnapshots&& r) {
    views += r.views.size();
    rendered += r.points * r.views.size();
  });
  const double snap_s = Seconds(t0);
  std::printf("| read %zu-point 2-floor PLY | %.2f s |\n", cloud.size(), read_s);
  std::printf("| snap all %zu rooms (%zu views, %d threads) | %.2f s (%.2fx the read) |\n", scene.truth.rooms.size(),
              views, DefaultThreadCount(), snap_s, snap_s / read_s);
  std::printf("| building splat throughput | %.1f M points/s per core |\n",
              rendered / snap_s / DefaultThreadCount() / 1e6);
  fs::remove_all(dir);
  // 3. Text encoding.
  const LexicalEncoder encoder;
  std::vector<std::string> texts;
  const std::vector<std::string> a = {"I'm", "we", "please", "quickly", "I want to", "where can I", "take me to"};
  const std::vector<std::string> b = {"eat",  "sleep", "wash",  "cook",  "read",
                                      "work", "rest",  "watch", "store", "dress"};
  const std::vector<std::string> c = {"something", "a sandwich", "my clothes", "the dishes", "a movie",
                                      "my hands",  "the boxes",  "a letter",   "the guests", "some soup"};
  for (const auto& x : a)
    for (const auto& y : b)
      for (const auto& z : c) texts.push_back(x + " " + y + " " + z);
  t0 = std::chrono::steady_clock::now();
  encoder.EncodeTexts(texts);
  const double cold = Seconds(t0);
  t0 = std::chrono::steady_clock::now();
  int rounds = 0;
  while (Seconds(t0) < 1.0) {
    encoder.EncodeTexts(texts);
    ++rounds;
  }
  const double warm = Seconds(t0) / rounds;
  std::printf("| lexical text encoding, %zu texts, first time (WordNet lookups) | %.0f texts/s |\n", texts.size(),
              texts.size() / cold);
  std::printf("| lexical text encoding, words seen before | %.0f texts/s |\n", texts.size() / warm);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s quality [--buildings N] [--segmented] [--instructions DIR] | speed [--points N]\n",
                 argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  int buildings = 10;
  bool segmented = false;
  uint64_t points = 10'000'000;
  fs::path instructions = fs::path(OPENPLACE_SOURCE_DIR) / "data" / "instructions";
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--buildings" && i + 1 < argc)
      buildings = std::atoi(argv[++i]);
    else if (arg == "--segmented")
      segmented = true;
    else if (arg == "--points" && i + 1 < argc)
      points = std::strtoull(argv[++i], nullptr, 10);
    else if (arg == "--instructions" && i + 1 < argc)
      instructions = argv[++i];
    else if (arg == "--opt" && i + 1 < argc)
      SetOption(argv[++i]);
    else {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  try {
    if (mode == "quality") return Quality(buildings, segmented, instructions);
    if (mode == "speed") return Speed(points);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
