#include "openplace/detect/map.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "openplace/io/json_number.h"
#include "openplace/io/room_types.h"
#include "openplace/segment/overlay.h"
#include "openplace/segment/region_detector.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/memory.h"
#include "openplace/util/softmax.h"
#include "openplace/util/version.h"

namespace openplace {

using json = nlohmann::json;

namespace {
constexpr const char* kMapFormat = "openplace-map";
constexpr int kMapFormatVersion = 2;
double Mm(double v) { return std::round(v * 1000.0) / 1000.0; }
double Micro(double v) { return std::round(v * 1e6) / 1e6; }
}  // namespace

const MapRoom* BuildingMap::FindRoom(int id) const {
  for (size_t i = 0; i < layout.rooms.size(); ++i) {
    if (layout.rooms[i].id == id) return &rooms[i];
  }
  return nullptr;
}

std::string BuildingMap::Typing() const {
  bool views = false, shape = false;
  for (const MapRoom& room : rooms) {
    views = views || room.embedding.informative();
    shape = shape || room.has_shape();
  }
  if (views && shape) return "views+shape";
  if (shape) return "shape";
  if (views) return "views";
  return "none";
}

std::vector<std::string> DefaultRoomTypes() { return RoomTypes(); }

std::vector<double> ViewPrototypeCosines(const MapRoom& room, const EmbeddingMatrix& prototypes) {
  std::vector<double> cosines(size_t(prototypes.rows()), -1.0);
  for (Eigen::Index t = 0; t < prototypes.rows(); ++t) {
    for (Eigen::Index k = 0; k < room.embedding.representatives.rows(); ++k) {
      cosines[size_t(t)] =
          std::max(cosines[size_t(t)], double(room.embedding.representatives.row(k).dot(prototypes.row(t))));
    }
  }
  return cosines;
}

bool TypeFusion::PrototypesFit(size_t types, Eigen::Index dimension) const {
  if (view_prototypes.rows() == 0 || view_prototypes.cols() != dimension) return false;
  if (view_prototype_types.empty()) return size_t(view_prototypes.rows()) == types;
  if (view_prototype_types.size() != size_t(view_prototypes.rows())) return false;
  return std::all_of(view_prototype_types.begin(), view_prototype_types.end(),
                     [&](int t) { return t >= 0 && size_t(t) < types; });
}

std::vector<double> TypePrototypeCosines(const std::vector<double>& row_cosines,
                                         const std::vector<int>& prototype_types, size_t types) {
  std::vector<double> best(types, 0.0);
  std::vector<bool> seen(types, false);
  for (size_t row = 0; row < row_cosines.size(); ++row) {
    const size_t t = prototype_types.empty() ? row : size_t(prototype_types[row]);
    best[t] = seen[t] ? std::max(best[t], row_cosines[row]) : row_cosines[row];
    seen[t] = true;
  }
  return best;
}

double ViewDistinctness(const std::vector<double>& type_cosines) {
  if (type_cosines.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(type_cosines.begin(), type_cosines.end());
  return *hi - *lo;
}

namespace {
// P_view over the vocabulary and the views' distinctness (0 without prototypes).
std::pair<std::vector<double>, double> ViewEvidence(const BuildingMap& map, const MapRoom& room,
                                                    const TypeFusion& fusion) {
  const size_t n = map.vocabulary.types.size();
  if (!room.embedding.informative()) return {std::vector<double>(n, n ? 1.0 / double(n) : 0.0), 0.0};
  if (!fusion.PrototypesFit(n, room.embedding.representatives.cols())) return {room.view_probabilities, 0.0};
  std::vector<double> logit =
      TypePrototypeCosines(ViewPrototypeCosines(room, fusion.view_prototypes), fusion.view_prototype_types, n);
  const double distinctness = ViewDistinctness(logit);
  for (double& l : logit) l *= fusion.view_scale;
  SoftmaxInPlace(logit);
  return {logit, distinctness};
}
}  // namespace

double PosteriorViewProbability(const BuildingMap& map, const std::vector<double>& view, size_t posterior_type) {
  const auto& vocab = map.vocabulary.types;
  const auto it = std::find(vocab.begin(), vocab.end(), map.posterior_types[posterior_type]);
  return it != vocab.end() ? view[size_t(it - vocab.begin())] : 1.0 / double(vocab.size());
}

std::vector<double> ViewLogEvidence(const BuildingMap& map, const std::vector<double>& view, bool centered) {
  const size_t n = map.posterior_types.size();
  std::vector<double> out(n);
  double mean = 0;
  for (size_t t = 0; t < n; ++t) {
    out[t] = std::log(std::max(1e-12, PosteriorViewProbability(map, view, t)));
    mean += out[t] / double(n);
  }
  if (centered) {
    for (double& v : out) v -= mean;
  }
  return out;
}

std::vector<double> FuseTypes(const BuildingMap& map, const MapRoom& room, const TypeFusion& fusion) {
  const size_t n = map.posterior_types.size();
  std::vector<double> logit(n, 0.0);
  const bool views = room.embedding.informative() && !room.view_probabilities.empty();
  const auto [view, distinctness] = views ? ViewEvidence(map, room, fusion) : std::pair<std::vector<double>, double>{};
  const bool zero_shot = views && !fusion.zero_shot_weights.empty() &&
                         fusion.PrototypesFit(map.vocabulary.types.size(), room.embedding.representatives.cols());
  const std::vector<double> log_view =
      views ? ViewLogEvidence(map, view, fusion.centered_views) : std::vector<double>{};
  const std::vector<double> log_zero_shot =
      zero_shot ? ViewLogEvidence(map, room.view_probabilities, fusion.centered_views) : std::vector<double>{};
  for (size_t t = 0; t < n; ++t) {
    if (room.has_shape() && t < room.shape_probabilities.size()) {
      logit[t] += fusion.shape_weight * std::log(std::max(1e-12, room.shape_probabilities[t]));
    }
    if (views) {
      double w = t < fusion.view_weights.size() ? fusion.view_weights[t] : fusion.view_weight;
      if (t < fusion.distinct_weights.size()) w += fusion.distinct_weights[t] * distinctness;
      logit[t] += w * log_view[t];
    }
    if (zero_shot && t < fusion.zero_shot_weights.size()) logit[t] += fusion.zero_shot_weights[t] * log_zero_shot[t];
    if (t < fusion.bias.size()) logit[t] += fusion.bias[t];
  }
  if (!views && !room.has_shape()) return std::vector<double>(n, n ? 1.0 / double(n) : 0.0);
  SoftmaxInPlace(logit);
  return logit;
}

void ApplyFusion(BuildingMap& map, const TypeFusion& fusion) {
  map.fusion = fusion;
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    MapRoom& room = map.rooms[i];
    room.type_probabilities = FuseTypes(map, room, fusion);
    const bool evidence = room.embedding.informative() || room.has_shape();
    const auto& p = room.type_probabilities;
    map.layout.rooms[i].type =
        evidence && !p.empty() ? map.posterior_types[size_t(std::max_element(p.begin(), p.end()) - p.begin())] : "";
    map.layout.rooms[i].types.clear();
  }
}

void BuildOptions::Check() const {
  segment.Check();
  snap.Check();
  kmeans.Check();
  Require(goal_clearance_m >= 0 && goal_clearance_m < 5, "build: goal clearance must be in [0, 5) m");
}

Goal FindGoal(const Polygon2& room, const std::vector<Eigen::Vector3f>& obstacle_points, double z_floor) {
  Goal goal;
  goal.position = Centroid(room);
  if (room.size() < 3) return goal;
  const Box2 box = Bounds(room);
  const GridSpec spec = GridSpec::Around(box, 0.05);
  if (spec.size() > (size_t(1) << 26)) return goal;  // absurdly large room: keep the centroid
  Grid<uint8_t> free(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) free.at(x, y) = PointInPolygon(room, spec.CellCenter(x, y)) ? 1 : 0;
  }
  for (const auto& p : obstacle_points) {
    const double h = p.z() - z_floor;
    if (h < 0.1 || h > 1.8) continue;
    const int x = spec.CellX(p.x()), y = spec.CellY(p.y());
    if (spec.Contains(x, y)) free.at(x, y) = 0;
  }
  const Grid<float> distance = DistanceTransform(free);
  const Vec2 centroid = Centroid(room);
  double best = -1, best_to_centroid = 1e300;
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (!free.at(x, y)) continue;
      // Cells are 5 cm: distances within half a cell are ties, broken toward the centroid.
      const double d = distance.at(x, y) * spec.cell_m;
      const double to_centroid = (spec.CellCenter(x, y) - centroid).norm();
      if (d > best + 0.5 * spec.cell_m || (d > best - 0.5 * spec.cell_m && to_centroid < best_to_centroid)) {
        if (d > best) best = d;
        best_to_centroid = to_centroid;
        goal.position = spec.CellCenter(x, y);
        goal.clearance_m = d;
      }
    }
  }
  return goal;
}

namespace {

BuildingMap EmptyMap(const Encoder& encoder, const BuildOptions& options) {
  BuildingMap map;
  map.openplace_version = kVersion;
  map.source = options.source;
  map.encoder = {encoder.Name(), encoder.Identity(), encoder.Dimension(), encoder.DefaultLogitScale(),
                 encoder.Options()};
  map.vocabulary = options.vocabulary;
  if (map.vocabulary.types.empty()) map.vocabulary.types = DefaultRoomTypes();
  if (map.vocabulary.templates.empty()) map.vocabulary.templates = encoder.DefaultPromptTemplates();
  map.posterior_types = options.shape_prior ? options.shape_prior->types() : map.vocabulary.types;
  map.shape_prior = options.shape_prior ? options.shape_prior->identity() : "";
  map.kmeans = options.kmeans;
  map.aggregation = options.aggregation;
  map.center_types = options.center_types;
  map.center_rooms = options.center_rooms;
  map.views_per_room = options.snap.cameras.views;
  return map;
}

// P_shape(type | room) for every room, from its polygon, its floor and (with
// a context stage) what its neighbours look like.
void AddShapeEvidence(BuildingMap& map, const BuildOptions& options) {
  if (!options.shape_prior) return;
  const auto probabilities = options.shape_prior->RoomProbabilities(map.layout);
  for (size_t i = 0; i < map.rooms.size(); ++i) map.rooms[i].shape_probabilities = probabilities[i];
}

}  // namespace

BuildingMap BuildMap(const PointCloud& cloud, const std::optional<BuildingLayout>& rooms, const Encoder& encoder,
                     const BuildOptions& options, const std::optional<std::filesystem::path>& snapshot_dir) {
  options.Check();
  BuildingMap map = EmptyMap(encoder, options);

  map.offset_m = cloud.offset;
  if (rooms) {
    map.layout = *rooms;  // in the input's coordinates
    TranslateLayout(map.layout, -cloud.offset);
    // Rooms without their doors: find the doors in the scan, as a
    // segmentation would, so that the shape prior reads them (whatever the
    // file's metadata says about openings it does not list).
    if (options.shape_prior && options.shape_prior->has_openings() && !ListsDoors(map.layout))
      ReplaceDoorsOfRooms(cloud, map.layout, options.segment);
  } else {
    SegmentOptions seg_options = options.segment;
    seg_options.progress = [&](std::string_view stage, double f) { ReportProgress(options.progress, stage, 0.3 * f); };
    Segmentation seg = SegmentPointCloud(cloud, seg_options);
    map.layout = std::move(seg.layout);
    map.notes = std::move(seg.notes);
    map.warnings = std::move(seg.warnings);
    map.segmented_floors = std::move(seg.floors);
  }
  if (encoder.NeedsLabels() && !cloud.has_labels()) {
    map.notes.push_back("the cloud has no per-point labels: the " + map.encoder.name +
                        " encoder reads labels, so rooms are " +
                        (options.shape_prior ? "typed by their shape alone" : "not typed (no shape prior either)"));
  }
  const EmbeddingMatrix type_embeddings = EncodeTypes(encoder, map.vocabulary, TypeEmbeddingUse::kViews);
  const double logit_scale = encoder.DefaultLogitScale();

  // Index of each room in the layout, to store results in layout order.
  std::unordered_map<int, size_t> slot;
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) slot[map.layout.rooms[i].id] = i;
  map.rooms.resize(map.layout.rooms.size());
  std::vector<bool> done(map.layout.rooms.size(), false);

  SnapOptions snap = options.snap;
  snap.progress = [&](std::string_view, double f) {
    ReportProgress(options.progress, "snap+encode", (rooms ? 0 : 0.3) + (rooms ? 1.0 : 0.7) * f);
  };
  SnapRooms(cloud, map.layout, snap, [&](RoomSnapshots&& snaps) {
    const size_t i = slot.at(snaps.room_id);
    MapRoom& room = map.rooms[i];
    std::vector<const View*> views;
    for (const View& v : snaps.views) views.push_back(&v);
    const EmbeddingMatrix embedded = encoder.EncodeViews(views);
    room.embedding = EmbedRoom(snaps.room_id, snaps.floor, embedded, options.kmeans);
    RoomInfo& info = map.layout.rooms[i];
    room.points = snaps.points;
    room.cameras_moved = snaps.cameras.moved;
    const FloorInfo* floor = map.layout.FindFloor(info.floor);
    // The snapped points (the room grown by a wall's thickness): walls and furniture are obstacles.
    const Goal goal = FindGoal(info.polygon, snaps.positions, floor ? floor->z_floor : 0.0);
    room.goal = goal.position;
    room.goal_clearance_m = goal.clearance_m;
    if (goal.clearance_m < options.goal_clearance_m) {
      map.notes.push_back("room " + std::to_string(info.id) + ": no free spot " +
                          std::to_string(options.goal_clearance_m) + " m from walls and furniture; its goal keeps " +
                          std::to_string(Mm(goal.clearance_m)) + " m");
    }
    if (!room.embedding.informative() && (!encoder.NeedsLabels() || cloud.has_labels())) {
      map.notes.push_back("room " + std::to_string(info.id) + ": its views show nothing the encoder can read" +
                          (options.shape_prior ? ", so it is typed by its shape alone" : ""));
    }
    if (snapshot_dir && options.write_snapshots) {
      WriteSnapshots(*snapshot_dir, snaps);
      for (size_t j = 0; j < snaps.views.size(); ++j) {
        room.snapshots.push_back("snapshots/room" + std::to_string(info.id) + "_view" + std::to_string(j) + ".png");
      }
    }
    done[i] = true;
  });
  // Rooms the snapper skipped (no floor): uninformative, one zero representative.
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    if (done[i]) continue;
    map.rooms[i].embedding.room_id = map.layout.rooms[i].id;
    map.rooms[i].embedding.floor = map.layout.rooms[i].floor;
    map.rooms[i].embedding.representatives = EmbeddingMatrix::Zero(1, encoder.Dimension());
    map.rooms[i].goal = Centroid(map.layout.rooms[i].polygon);
  }
  // Typing needs every room (the centring uses the building's mean).
  std::vector<const RoomEmbedding*> embeddings;
  for (const MapRoom& room : map.rooms) embeddings.push_back(&room.embedding);
  const std::vector<RoomTyping> typing =
      TypeRooms(embeddings, type_embeddings, logit_scale, options.aggregation, options.center_types);
  for (size_t i = 0; i < map.rooms.size(); ++i) map.rooms[i].view_probabilities = typing[i].probabilities;
  AddShapeEvidence(map, options);
  ApplyFusion(map, options.fusion);
  PrepareForQueries(map);
  return map;
}

BuildingMap BuildMapWithoutViews(const BuildingLayout& rooms, const Encoder& encoder, const BuildOptions& options) {
  options.Check();
  BuildingMap map = EmptyMap(encoder, options);
  map.layout = rooms;
  map.rooms.resize(map.layout.rooms.size());
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    MapRoom& room = map.rooms[i];
    room.embedding.room_id = map.layout.rooms[i].id;
    room.embedding.floor = map.layout.rooms[i].floor;
    room.embedding.representatives = EmbeddingMatrix::Zero(1, encoder.Dimension());
    room.view_probabilities.assign(map.vocabulary.types.size(), 1.0 / double(map.vocabulary.types.size()));
    room.goal = Centroid(map.layout.rooms[i].polygon);
  }
  map.notes.push_back("a 2D map has no views: rooms are typed by their shape alone, and goals are room centroids");
  AddShapeEvidence(map, options);
  ApplyFusion(map, options.fusion);
  PrepareForQueries(map);
  return map;
}

namespace {

// Builds into a temporary directory beside `dir`, then swaps it into place.
BuildingMap BuildIntoDirectory(const std::filesystem::path& dir,
                               const std::function<BuildingMap(const std::filesystem::path& snapshots)>& build) {
  BuildingMap map;
  ReplaceDirectory(dir, "map.json", [&](const std::filesystem::path& temp) {
    std::error_code error;
    std::filesystem::create_directories(temp / "snapshots", error);
    if (error) throw FileError((temp / "snapshots").string(), "cannot create folder: " + error.message());
    map = build(temp / "snapshots");
    WriteMapFiles(temp, map);
    // Overlays with the rooms' types, where the build has the floors' maps.
    std::map<int, std::string> types;
    for (const RoomInfo& room : map.layout.rooms) types[room.id] = room.type;
    for (const FloorSegmentation& floor : map.segmented_floors) {
      const std::string name = "floor" + std::to_string(floor.maps.floor_index);
      WritePng(temp / (name + "_overlay.png"),
               FloorOverlay(floor, RoomLabels(map.layout, floor.maps.floor_index, types)));
      // The room ids map.json's floor grid names, and the occupancy a robot
      // navigates by (openplace export --format ros): ROS's trinary values,
      // free 254 / occupied 0 / unknown 205, first row = highest y.
      WritePng(temp / (name + "_rooms.png"), LabelsToImage(floor.rooms));
      WritePng(temp / (name + "_occupancy.png"), OccupancyImage(floor));
    }
  });
  return map;
}

}  // namespace

BuildingMap BuildMapDirectory(const PointCloud& cloud, const std::optional<BuildingLayout>& rooms,
                              const Encoder& encoder, const BuildOptions& options, const std::filesystem::path& dir) {
  return BuildIntoDirectory(
      dir, [&](const std::filesystem::path& snapshots) { return BuildMap(cloud, rooms, encoder, options, snapshots); });
}

BuildingMap BuildMapDirectoryWithoutViews(const BuildingLayout& rooms, const Encoder& encoder,
                                          const BuildOptions& options, const std::filesystem::path& dir,
                                          std::vector<FloorSegmentation> segmented_floors) {
  return BuildIntoDirectory(dir, [&](const std::filesystem::path&) {
    BuildingMap map = BuildMapWithoutViews(rooms, encoder, options);
    map.segmented_floors = std::move(segmented_floors);
    return map;
  });
}

void WriteMapFiles(const std::filesystem::path& dir, const BuildingMap& map) {
  // embeddings.bin: the representatives of every room, float32 little-endian,
  // row after row, in room order.
  std::string bytes;
  json rooms = json::array();
  BuildingLayout in_input = map.layout;
  TranslateLayout(in_input, map.offset_m);
  if (!map.offset_m.isZero()) in_input.metadata["offset_m"] = {map.offset_m.x(), map.offset_m.y(), map.offset_m.z()};
  json layout = LayoutToJson(in_input);
  size_t row = 0;
  const int dim = map.encoder.dimension;
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    const MapRoom& room = map.rooms[i];
    const EmbeddingMatrix& reps = room.embedding.representatives;
    Require(reps.cols() == dim, "map: room " + std::to_string(map.layout.rooms[i].id) +
                                    " has embeddings of dimension " + std::to_string(reps.cols()) +
                                    ", the encoder's is " + std::to_string(dim));
    static_assert(sizeof(float) == 4);
    const size_t begin = bytes.size();
    bytes.resize(begin + size_t(reps.size()) * 4);
    std::memcpy(bytes.data() + begin, reps.data(), size_t(reps.size()) * 4);  // x86/ARM little-endian hosts
    json& r = layout["rooms"][i];
    const auto named = [](const std::vector<std::string>& types, const std::vector<double>& p) {
      json out = json::object();
      for (size_t t = 0; t < types.size() && t < p.size(); ++t) out[types[t]] = Micro(p[t]);
      return out;
    };
    r["type_probabilities"] = named(map.posterior_types, room.type_probabilities);
    r["view_probabilities"] = named(map.vocabulary.types, room.view_probabilities);
    if (room.has_shape()) r["shape_probabilities"] = named(map.posterior_types, room.shape_probabilities);
    json evidence = json::array();
    if (room.has_shape()) evidence.push_back("shape");
    if (room.embedding.informative()) evidence.push_back("views");
    r["evidence"] = evidence;
    r["informative"] = room.embedding.informative();
    r["goal"] = json::array({Mm(room.goal.x() + map.offset_m.x()), Mm(room.goal.y() + map.offset_m.y())});
    r["goal_clearance_m"] = Mm(room.goal_clearance_m);
    r["views"] = room.embedding.views;
    r["informative_views"] = room.embedding.informative_views;
    r["points"] = room.points;
    r["cameras_moved"] = room.cameras_moved;
    r["embedding"] = {{"row", row}, {"rows", reps.rows()}};
    r["snapshots"] = room.snapshots;
    row += size_t(reps.rows());
  }
  json doc = {
      {"format", kMapFormat},
      {"format_version", kMapFormatVersion},
      {"openplace_version", map.openplace_version},
      {"source", map.source},
      {"encoder",
       {{"name", map.encoder.name},
        {"identity", map.encoder.identity},
        {"dimension", dim},
        {"logit_scale", map.encoder.logit_scale},
        {"options", map.encoder.options}}},
      {"lookup",
       {{"views_per_room", map.views_per_room},
        {"k", map.kmeans.k},
        {"kmeans_seed", map.kmeans.seed},
        {"representatives", "k-means centroids, renormalised"},
        {"aggregation", AggregationName(map.aggregation)},
        {"center_types", map.center_types},
        {"center_rooms", map.center_rooms}}},
      {"vocabulary", {{"types", map.vocabulary.types}, {"templates", map.vocabulary.templates}}},
      {"typing",
       {{"evidence", map.Typing()},
        {"types", map.posterior_types},
        {"shape_prior", map.shape_prior},
        {"fusion",
         {{"shape_weight", map.fusion.shape_weight},
          {"view_weight", map.fusion.view_weight},
          {"view_weights", map.fusion.view_weights},
          {"zero_shot_weights", map.fusion.zero_shot_weights},
          {"distinct_weights", map.fusion.distinct_weights},
          {"centered_views", map.fusion.centered_views},
          {"bias", map.fusion.bias},
          {"view_prototypes", map.fusion.view_prototypes.rows() > 0},
          {"view_scale", map.fusion.view_scale}}}}},
      {"embeddings",
       {{"file", "embeddings.bin"}, {"dtype", "float32"}, {"byte_order", "little"}, {"rows", row}, {"dimension", dim}}},
      {"floors", layout["floors"]},
      {"rooms", layout["rooms"]},
      {"notes", map.notes}};
  if (layout.contains("metadata")) doc["metadata"] = layout["metadata"];
  AtomicFile file(dir / "embeddings.bin");
  file.Write(bytes.data(), bytes.size());
  file.Commit();
  WriteFileAtomically(dir / "map.json", doc.dump(1) + "\n");
}

namespace {

// The "typing" object of map.json (format 2); format 1 maps were typed from views only.
void ReadTyping(const json& doc, BuildingMap& map) {
  if (!doc.contains("typing")) {
    map.posterior_types = map.vocabulary.types;
    return;
  }
  const json& typing = doc.at("typing");
  map.posterior_types = typing.at("types").get<std::vector<std::string>>();
  map.shape_prior = typing.value("shape_prior", "");
  const json& fusion = typing.at("fusion");
  map.fusion.shape_weight = fusion.value("shape_weight", 1.0);
  map.fusion.view_weight = fusion.value("view_weight", 1.0);
  map.fusion.view_weights = fusion.value("view_weights", std::vector<double>{});
  map.fusion.zero_shot_weights = fusion.value("zero_shot_weights", std::vector<double>{});
  map.fusion.distinct_weights = fusion.value("distinct_weights", std::vector<double>{});
  map.fusion.centered_views = fusion.value("centered_views", false);
  map.fusion.bias = fusion.value("bias", std::vector<double>{});
}

// Everything of room `i` but its embedding rows.
void ReadRoomFields(const json& r, const BuildingMap& map, size_t i, MapRoom& room) {
  room.embedding.views = JsonIntegerOr<int>(r, "views", 0);
  room.embedding.informative_views = JsonIntegerOr<int>(r, "informative_views", 0);
  const auto read = [&](const char* key, const std::vector<std::string>& types) {
    std::vector<double> p;
    if (!r.contains(key)) return p;
    const json& named = r.at(key);
    for (const auto& type : types) p.push_back(named.value(type, 0.0));
    return p;
  };
  room.type_probabilities = read("type_probabilities", map.posterior_types);
  room.view_probabilities = r.contains("view_probabilities") ? read("view_probabilities", map.vocabulary.types)
                                                             : read("type_probabilities", map.vocabulary.types);
  room.shape_probabilities = read("shape_probabilities", map.posterior_types);
  const auto goal = r.value("goal", std::vector<double>{});
  room.goal = goal.size() == 2 ? Vec2(goal[0], goal[1]) : Centroid(map.layout.rooms[i].polygon);
  room.goal_clearance_m = r.value("goal_clearance_m", 0.0);
  room.points = JsonIntegerOr<size_t>(r, "points", size_t(0));
  room.cameras_moved = JsonIntegerOr<int>(r, "cameras_moved", 0);
  room.snapshots = r.value("snapshots", std::vector<std::string>{});
}

}  // namespace

BuildingMap ReadMap(const std::filesystem::path& dir) {
  const auto json_path = dir / "map.json";
  if (!std::filesystem::is_directory(dir))
    throw FileError(dir.string(), "not a map directory (make one with openplace build)");
  json doc;
  try {
    doc = json::parse(ReadFileToString(json_path, size_t(1) << 28));
  } catch (const json::exception& e) {
    throw FileError(json_path.string(), std::string("not valid JSON: ") + e.what());
  }
  BuildingMap map;
  try {
    if (doc.value("format", "") != kMapFormat)
      throw Error("not an openplace map (format is not '" + std::string(kMapFormat) + "')");
    if (JsonIntegerOr<int>(doc, "format_version", 0) > kMapFormatVersion)
      throw Error("made by a newer openplace (format_version " +
                  std::to_string(JsonIntegerOr<int>(doc, "format_version", 0)) + ")");
    map.openplace_version = doc.value("openplace_version", "");
    map.source = doc.value("source", "");
    const json& enc = doc.at("encoder");
    map.encoder = {enc.value("name", ""), enc.at("identity").get<std::string>(), JsonIntegerAt<int>(enc, "dimension"),
                   enc.value("logit_scale", 1.0), enc.value("options", json::object())};
    if (map.encoder.dimension < 1 || map.encoder.dimension > (1 << 20)) throw Error("encoder dimension out of range");
    const json& lookup = doc.at("lookup");
    map.views_per_room = JsonIntegerOr<int>(lookup, "views_per_room", 0);
    map.kmeans.k = JsonIntegerOr<int>(lookup, "k", 3);
    map.kmeans.seed = JsonIntegerOr<uint64_t>(lookup, "kmeans_seed", uint64_t(1));
    map.aggregation = ParseAggregation(lookup.value("aggregation", "max"));
    map.center_types = lookup.value("center_types", true);
    map.center_rooms = lookup.value("center_rooms", false);
    map.vocabulary.types = doc.at("vocabulary").at("types").get<std::vector<std::string>>();
    map.vocabulary.templates = doc.at("vocabulary").value("templates", std::vector<std::string>{});
    ReadTyping(doc, map);
    map.notes = doc.value("notes", std::vector<std::string>{});
    map.layout = LayoutFromJson({{"floors", doc.at("floors")}, {"rooms", doc.at("rooms")}});
  } catch (const json::exception& e) {
    throw FileError(json_path.string(), std::string("bad map: ") + e.what());
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw FileError(json_path.string(), e.what());
  }
  const int dim = map.encoder.dimension;
  size_t total_rows = 0;
  std::string bin_name;
  try {
    const json& embeddings = doc.at("embeddings");
    total_rows = JsonIntegerOr<size_t>(embeddings, "rows", size_t(0));
    bin_name = embeddings.value("file", std::string("embeddings.bin"));
  } catch (const json::exception& e) {
    throw FileError(json_path.string(), std::string("bad map: ") + e.what());
  }
  // A file beside map.json, never a path that leads elsewhere.
  if (bin_name.empty() || bin_name.find_first_of("/\\") != std::string::npos || bin_name == "." || bin_name == "..") {
    throw FileError(json_path.string(), "embeddings.file must be a file name in the map directory");
  }
  const auto bin_path = dir / bin_name;
  // The size is checked before reading, divided rather than multiplied: a row
  // count from a damaged file must neither wrap around nor make us read a
  // file of any size.
  const size_t row_bytes = size_t(dim) * 4;
  std::error_code size_error;
  const uintmax_t bin_size = std::filesystem::file_size(bin_path, size_error);
  if (size_error) throw FileError(bin_path.string(), "cannot be read: " + size_error.message());
  if (bin_size % row_bytes != 0 || bin_size / row_bytes != total_rows) {
    throw FileError(bin_path.string(), "holds " + std::to_string(bin_size) + " bytes, map.json says " +
                                           std::to_string(total_rows) + " rows of " + std::to_string(dim) + " float32");
  }
  CheckMemoryBudget(bin_size, "the map's embeddings", bin_path);
  const std::string bytes = ReadFileToString(bin_path, size_t(bin_size));
  if (bytes.size() != bin_size) throw FileError(bin_path.string(), "changed while it was read");
  map.rooms.resize(map.layout.rooms.size());
  const json& rooms = doc.at("rooms");
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    const json& r = rooms[i];
    MapRoom& room = map.rooms[i];
    try {
      const size_t row = JsonIntegerAt<size_t>(r.at("embedding"), "row");
      const size_t count = JsonIntegerAt<size_t>(r.at("embedding"), "rows");
      if (count == 0 || count > total_rows || row > total_rows - count) throw Error("embedding rows out of range");
      room.embedding.room_id = map.layout.rooms[i].id;
      room.embedding.floor = map.layout.rooms[i].floor;
      room.embedding.representatives = EmbeddingMatrix(Eigen::Index(count), dim);
      std::memcpy(room.embedding.representatives.data(), bytes.data() + row * row_bytes, count * row_bytes);
      if (!room.embedding.representatives.allFinite()) {
        throw FileError(bin_path.string(), "room " + std::to_string(map.layout.rooms[i].id) +
                                               ": its embeddings hold values that are not finite numbers");
      }
      ReadRoomFields(r, map, i, room);
    } catch (const FileError&) {
      throw;
    } catch (const std::exception& e) {
      throw FileError(json_path.string(), "room " + std::to_string(map.layout.rooms[i].id) + ": " + e.what());
    }
  }
  PrepareForQueries(map);
  return map;
}

void PrepareForQueries(BuildingMap& map) {
  const int dim = map.encoder.dimension;
  Eigen::VectorXf mean = Eigen::VectorXf::Zero(dim);
  int count = 0;
  for (const MapRoom& room : map.rooms) {
    if (!room.embedding.informative()) continue;
    for (Eigen::Index r = 0; r < room.embedding.representatives.rows(); ++r) {
      mean += room.embedding.representatives.row(r).transpose();
      ++count;
    }
  }
  // With fewer than 2 informative rooms there is nothing to contrast.
  const bool center = map.center_rooms && count >= 2 && map.rooms.size() >= 2;
  if (count > 0) mean /= float(count);
  Eigen::Index rows = 0;
  for (MapRoom& room : map.rooms) {
    room.centered = room.embedding.representatives;
    if (room.embedding.informative()) rows += room.centered.rows();
    if (!center || !room.embedding.informative()) continue;
    for (Eigen::Index r = 0; r < room.centered.rows(); ++r) {
      room.centered.row(r) -= mean.transpose();
      const float norm = room.centered.row(r).norm();
      if (norm > 1e-12f) room.centered.row(r) /= norm;
    }
  }
  map.query_matrix.resize(rows, dim);
  map.query_room.clear();
  Eigen::Index row = 0;
  for (size_t i = 0; i < map.rooms.size(); ++i) {
    const MapRoom& room = map.rooms[i];
    if (!room.embedding.informative()) continue;
    for (Eigen::Index r = 0; r < room.centered.rows(); ++r, ++row) {
      map.query_matrix.row(row) = room.centered.row(r);
      map.query_room.push_back(int(i));
    }
  }
}

namespace {

// y = M x for a column-major M (rows x cols), skipping zero entries of x.
// The build targets the x86-64 baseline (SSE2), and this product is most of
// a query's time (300 x 4096 for a 100-room building); an AVX2 + FMA copy,
// chosen once at run time (not by an ifunc resolver, which ThreadSanitizer
// cannot load), runs it about twice as fast on the machines that have it.
// Inlined into both copies below, so each is compiled for its own target.
__attribute__((always_inline)) inline void ProductColumns(const float* m, Eigen::Index rows, Eigen::Index cols,
                                                          const float* x, float* y) {
  for (Eigen::Index r = 0; r < rows; ++r) y[r] = 0;
  for (Eigen::Index c = 0; c < cols; ++c) {
    const float xc = x[c];
    if (xc == 0) continue;
    const float* column = m + c * rows;
    for (Eigen::Index r = 0; r < rows; ++r) y[r] += xc * column[r];
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) void ProductColumnsAvx2(const float* m, Eigen::Index rows, Eigen::Index cols,
                                                            const float* x, float* y) {
  ProductColumns(m, rows, cols, x, y);
}
#endif

void Product(const Eigen::MatrixXf& m, const Eigen::VectorXf& x, Eigen::VectorXf& y) {
  y.resize(m.rows());
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2) {
    ProductColumnsAvx2(m.data(), m.rows(), m.cols(), x.data(), y.data());
    return;
  }
#endif
  ProductColumns(m.data(), m.rows(), m.cols(), x.data(), y.data());
}

}  // namespace

std::vector<double> RoomSimilarities(const BuildingMap& map, const Eigen::VectorXf& text) {
  std::vector<double> similarities(map.rooms.size(), 0);
  if (map.query_matrix.rows() == 0) return similarities;  // no informative room
  Require(map.query_matrix.cols() == text.size(), "lookup: text and room embeddings differ in dimension");
  // Cosines of every representative; only the columns of the text's
  // non-zero entries are summed (a sparse text costs its non-zeros).
  Eigen::VectorXf cos;
  Product(map.query_matrix, text, cos);
  std::vector<int> seen(map.rooms.size(), 0);
  for (Eigen::Index r = 0; r < cos.size(); ++r) {
    const size_t i = size_t(map.query_room[size_t(r)]);
    const double c = cos[r];
    if (map.aggregation == Aggregation::kMax) {
      similarities[i] = seen[i] ? std::max(similarities[i], c) : c;
    } else {
      similarities[i] += c;
    }
    ++seen[i];
  }
  if (map.aggregation == Aggregation::kMean) {
    for (size_t i = 0; i < similarities.size(); ++i) {
      if (seen[i]) similarities[i] /= seen[i];
    }
  }
  return similarities;
}

}  // namespace openplace
