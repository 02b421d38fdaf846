#pragma once
// A building map (`openplace build`): rooms with their representative view
// embeddings, predicted types and navigation goals, ready for queries. On
// disk, a map directory holds map.json, embeddings.bin and snapshots/ (see
// docs/FORMATS.md).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "openplace/detect/room_shape.h"
#include "openplace/encode/encoder.h"
#include "openplace/encode/lookup.h"
#include "openplace/io/layout.h"
#include "openplace/io/point_cloud.h"
#include "openplace/segment/segment.h"
#include "openplace/snap/snap.h"
#include "openplace/util/logging.h"

namespace openplace {

// P(type | room) from two kinds of evidence, fused log-linearly:
//   log P(t | room) = shape_weight * log P_shape(t) + (view_weight_t + distinct_weight_t * d) * log P_view(t)
//                   + zero_shot_weight_t * log P_zero-shot(t) + bias_t + const,
// where d (with prototypes) is how distinct the room's views are: the spread
// of their best cosines with the types' prototypes. A room whose views show
// only walls and floor is about as close to every type; a furnished one is
// much closer to one, and its views are trusted more.
// The weights are fitted on validation data (openplace calibrate) and stored
// in the calibration file; a room without one kind of evidence has a
// uniform factor for it.
//
// P_zero-shot is the typing of the build (the views against the type names,
// MapRoom::view_probabilities). P_view is that same typing, or, when the
// calibration learned view prototypes (clusters of the mean representatives
// of the rooms of each type in its validation buildings: a type's rooms may
// look several ways, such as a generator's kitchens and a real plan's),
// softmax_t(view_scale * max over t's prototypes p of max_k cos(rep_k, p));
// then the zero-shot typing may enter as a second view term.
struct TypeFusion {
  double shape_weight = 1.0;
  double view_weight = 1.0;
  std::vector<double> view_weights;       // per posterior type, replacing view_weight when given: how far the
                                          // views are trusted for each type (a corridor's views show walls)
  std::vector<double> distinct_weights;   // per posterior type, with prototypes: extra view weight per unit of
                                          // the views' distinctness d; empty: none
  std::vector<double> zero_shot_weights;  // per posterior type, with prototypes: weight of the zero-shot
                                          // typing beside them; empty: not used
  std::vector<double> bias;               // per posterior type; empty = no bias
  EmbeddingMatrix view_prototypes;        // unit rows (zero: no example); empty: P_view is the zero-shot typing
  std::vector<int> view_prototype_types;  // vocabulary type of each prototype row; empty: row t is type t
  double view_scale = 10.0;               // temperature over the prototype cosines
  // Each view term enters as log P(t) minus its mean over the types (the
  // centred log-probabilities, s * (cos_t - mean cos) for the prototypes):
  // views that look alike for every type (walls and floor only) then add
  // nothing, whatever the per-type weights. False in files written before.
  bool centered_views = false;
  // The vocabulary type of prototype row `row`.
  int PrototypeType(size_t row) const { return view_prototype_types.empty() ? int(row) : view_prototype_types[row]; }
  // Whether the prototypes can type a map with `types` vocabulary types and embeddings of `dimension`.
  bool PrototypesFit(size_t types, Eigen::Index dimension) const;
};

struct MapRoom {
  RoomEmbedding embedding;
  std::vector<double> type_probabilities;   // fused P(type | room), per BuildingMap::posterior_types
  std::vector<double> view_probabilities;   // from the views, per map vocabulary type (uniform without views)
  std::vector<double> shape_probabilities;  // from the shape prior, per posterior type (empty without a prior)
  bool has_shape() const { return !shape_probabilities.empty(); }
  Vec2 goal{0, 0};              // navigation goal inside the room
  double goal_clearance_m = 0;  // its distance to the nearest obstacle or outline
  size_t points = 0;            // points rendered into its views
  int cameras_moved = 0;
  std::vector<std::string> snapshots;  // paths relative to the map directory
  // Derived, not stored: the representatives minus the building's mean
  // representative, renormalised (see BuildingMap::center_rooms).
  EmbeddingMatrix centered;
};

struct EncoderRecord {
  std::string name;      // "lexical"
  std::string identity;  // Encoder::Identity()
  int dimension = 0;
  double logit_scale = 1;  // default temperature of room scores
  nlohmann::json options = nlohmann::json::object();
};

struct BuildingMap {
  BuildingLayout layout;       // floors and rooms; room.type is the predicted label ("" when uninformative)
  std::vector<MapRoom> rooms;  // parallel to layout.rooms
  EncoderRecord encoder;
  RoomTypeVocabulary vocabulary;
  // The types of P(type | room): the shape prior's (the vocabulary plus
  // "other") when a prior was used, else the vocabulary.
  std::vector<std::string> posterior_types;
  std::string shape_prior;  // identity of the prior used; empty: none
  TypeFusion fusion;        // what type_probabilities were fused with
  KMeansOptions kmeans;
  Aggregation aggregation = Aggregation::kMax;
  bool center_types = true;
  // Instruction similarity on representatives minus the building's mean
  // representative: what all rooms show (walls, floor, ceiling) is removed,
  // so a room is scored by what sets it apart.
  bool center_rooms = false;
  int views_per_room = 0;
  std::string openplace_version;
  std::string source;  // the input it was built from
  std::vector<std::string> notes;
  std::vector<std::string> warnings;  // of this build, also in notes; not stored
  // The segmentation's floors when the build segmented (its maps and room
  // grids), for floor<K>_overlay.png with the rooms' types; not stored.
  std::vector<FloorSegmentation> segmented_floors;
  // A scan re-centred while it was read (PointCloud::offset): the layout and
  // goals are relative to it in memory; map.json gets them in the input's
  // coordinates (layout + offset_m). Zero after ReadMap.
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  // Derived by PrepareForQueries: every representative as a column-major
  // (representatives x dimension) matrix, so that a sparse text embedding
  // touches only its non-zero columns, and the room of each row.
  Eigen::MatrixXf query_matrix;
  std::vector<int> query_room;
  const MapRoom* FindRoom(int id) const;
  // How rooms are typed: "views+shape", "shape" (no room has readable views:
  // an unlabelled scan with the lexical encoder, or a 2D map), "views" (no
  // shape prior) or "none". Calibrations are made per typing.
  std::string Typing() const;
};

struct BuildOptions {
  SegmentOptions segment;  // used when no rooms are given
  SnapOptions snap;
  KMeansOptions kmeans;                         // K representative views per room (default 3)
  Aggregation aggregation = Aggregation::kMax;  // room-to-text similarity over the representatives
  RoomTypeVocabulary vocabulary;                // empty types: DefaultRoomTypes()
  bool center_types = true;                     // type similarities relative to the building's mean (see TypeRooms)
  bool center_rooms =
      false;  // instruction similarities on centred representatives (BuildingMap::center_rooms); measured no gain
  double goal_clearance_m = 0.4;                // wanted distance of a goal from walls and furniture
  bool write_snapshots = true;                  // keep the views as PNGs in snapshots/
  const RoomShapePrior* shape_prior = nullptr;  // room-shape evidence; null: views only
  TypeFusion fusion;                            // how shape and view evidence are fused (from the calibration)
  std::string source;                           // what the map is built from (recorded in map.json)
  ProgressCallback progress;
  void Check() const;
};

// RoomTypes() (io/room_types.h): the vocabulary of the instruction bank.
std::vector<std::string> DefaultRoomTypes();

// Segments (unless `rooms` is given), snaps and encodes. `snapshot_dir`, when
// set, receives the PNGs as they are rendered.
BuildingMap BuildMap(const PointCloud& cloud, const std::optional<BuildingLayout>& rooms, const Encoder& encoder,
                     const BuildOptions& options, const std::optional<std::filesystem::path>& snapshot_dir = {});

// A map of given rooms without views (a 2D map): rooms are typed by their
// shape alone; every representative is zero.
BuildingMap BuildMapWithoutViews(const BuildingLayout& rooms, const Encoder& encoder, const BuildOptions& options);

// Recomputes every room's type_probabilities and the layout's room types
// from the stored evidence with `fusion`.
void ApplyFusion(BuildingMap& map, const TypeFusion& fusion);
// Per prototype row, the largest cosine with the room's representatives.
std::vector<double> ViewPrototypeCosines(const MapRoom& room, const EmbeddingMatrix& prototypes);
// Per vocabulary type, the largest of `row_cosines` over the type's
// prototype rows (0, a zero prototype's cosine, for a type without rows).
std::vector<double> TypePrototypeCosines(const std::vector<double>& row_cosines,
                                         const std::vector<int>& prototype_types, size_t types);
// The distinctness d of a room's views: max - min of its per-type prototype cosines.
double ViewDistinctness(const std::vector<double>& type_cosines);
// `view` (over the vocabulary) at posterior type `posterior_type`: a type
// outside the vocabulary ("other") gets the vocabulary's mean probability,
// no evidence either way.
double PosteriorViewProbability(const BuildingMap& map, const std::vector<double>& view, size_t posterior_type);
// The log of `view` (over the vocabulary) per posterior type, minus its mean
// over the posterior types when `centered`.
std::vector<double> ViewLogEvidence(const BuildingMap& map, const std::vector<double>& view, bool centered);
// Fused P(type | room) over map.posterior_types.
std::vector<double> FuseTypes(const BuildingMap& map, const MapRoom& room, const TypeFusion& fusion);

// BuildMap into `dir` atomically: everything goes to a temporary directory
// beside it, which is renamed onto `dir` (replacing an older map) at the end.
BuildingMap BuildMapDirectory(const PointCloud& cloud, const std::optional<BuildingLayout>& rooms,
                              const Encoder& encoder, const BuildOptions& options, const std::filesystem::path& dir);
// BuildMapWithoutViews into `dir` atomically.
// `segmented_floors` (from SegmentOccupancyMap) give the map's overlays.
BuildingMap BuildMapDirectoryWithoutViews(const BuildingLayout& rooms, const Encoder& encoder,
                                          const BuildOptions& options, const std::filesystem::path& dir,
                                          std::vector<FloorSegmentation> segmented_floors = {});

// map.json + embeddings.bin in an existing directory (each file atomic).
void WriteMapFiles(const std::filesystem::path& dir, const BuildingMap& map);
// Throws FileError naming the file and the problem.
BuildingMap ReadMap(const std::filesystem::path& dir);

// Fills MapRoom::centered (BuildMap and ReadMap call it).
void PrepareForQueries(BuildingMap& map);

// Cosine similarity of every room with a text embedding (0 for rooms whose
// views told the encoder nothing), in layout order.
std::vector<double> RoomSimilarities(const BuildingMap& map, const Eigen::VectorXf& text);

// Navigation goal: the free cell inside `room` farthest from obstacles (points
// between 0.1 m and 1.8 m above the floor) and from the outline.
struct Goal {
  Vec2 position{0, 0};
  double clearance_m = 0;
};
Goal FindGoal(const Polygon2& room, const std::vector<Eigen::Vector3f>& obstacle_points, double z_floor);

}  // namespace openplace
