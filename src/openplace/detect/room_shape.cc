#include "openplace/detect/room_shape.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "openplace/io/room_types.h"
#include "openplace/segment/grid.h"
#include "openplace/segment/region_detector.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/softmax.h"

namespace openplace {

using json = nlohmann::json;

void RoomShapeOptions::Check() const {
  Require(contact_m > 0 && contact_m < 5, "room shape: contact distance must be in (0, 5) m");
  Require(min_contact_m >= 0, "room shape: minimum contact must be >= 0 m");
  Require(sample_step_m > 0.001 && sample_step_m <= 1, "room shape: sample step must be in (0.001, 1] m");
  Require(raster_cell_m > 0.001 && raster_cell_m <= 1, "room shape: raster cell must be in (0.001, 1] m");
}

const std::vector<std::string>& RoomShapeFeatureNames() {
  static const std::vector<std::string> names = {
      "area_m2",                  // polygon area
      "perimeter_m",              // polygon perimeter
      "short_side_m",             // short side of the minimum-area enclosing rectangle
      "long_side_m",              // its long side
      "elongation",               // long side / short side
      "compactness",              // 4 pi A / P^2 (1 for a disc)
      "rectangularity",           // A / area of the enclosing rectangle
      "inscribed_radius_m",       // largest distance from inside to the outline
      "mean_half_width_m",        // mean distance from inside to the outline
      "neighbours",               // rooms sharing >= min_contact_m of boundary
      "shared_fraction",          // share of the perimeter within contact_m of another room
      "area_rank",                // 0 = smallest room of the floor, 1 = largest
      "area_share",               // A / total room area of the floor
      "rooms_on_floor",           // rooms of the floor
      "largest_neighbour_ratio",  // area of the largest neighbour / A (0 without neighbours)
      "centrality",               // distance of the centroid from the floor's centroid / sqrt(floor area)
      "hub",                      // neighbours / the most neighbours of a room on the floor
      // Openings (LayoutKnowsOpenings): doors of the room to other rooms and
      // to the outside (open-plan connections are not doors), and 1 when the
      // layout says where its doors are (0: the door counts mean nothing).
      "doors",
      "doors_outside",
      "openings_known",
      // Open connections (no wall between two rooms: an open kitchen, a hall
      // that opens onto the living room), also read only where the layout
      // knows its openings: how many, and their summed width / perimeter.
      "open_connections",
      "open_width_share",
  };
  return names;
}

// Where the opening features sit in RoomShapeFeatureNames().
constexpr size_t kDoorsFeature = 17, kDoorsOutsideFeature = 18, kOpeningsKnownFeature = 19,
                 kOpenConnectionsFeature = 20, kOpenWidthShareFeature = 21;

std::string ShapePriorType(const std::string& type) {
  const auto& types = RoomTypes();
  if (std::find(types.begin(), types.end(), type) != types.end()) return type;
  if (type == "restroom" || type == "toilet") return "bathroom";
  if (type == "hallway" || type == "entrance" || type == "hall") return "corridor";
  if (type == "storage" || type == "wardrobe") return "closet";
  return "other";
}

namespace {

double Perimeter(const Polygon2& p) {
  double sum = 0;
  for (size_t i = 0; i < p.size(); ++i) sum += (p[(i + 1) % p.size()] - p[i]).norm();
  return sum;
}

// Largest and mean distance from the polygon's inside to its outline, on a
// raster (the exact medial axis is not needed for a feature).
std::pair<double, double> InsideDistances(const Polygon2& polygon, double cell_m) {
  const Box2 box = Bounds(polygon);
  // Rooms of a few hundred square metres stay within a few million cells;
  // larger ones get coarser cells.
  double cell = cell_m;
  while ((box.Width() / cell + 3) * (box.Height() / cell + 3) > 4e6) cell *= 2;
  const GridSpec spec = GridSpec::Around(box, cell);
  Grid<uint8_t> inside(spec, 0);
  // Scanline fill: per row, the crossings of the polygon's edges.
  std::vector<double> xs;
  for (int y = 0; y < spec.height; ++y) {
    const double wy = spec.CellCenter(0, y).y();
    xs.clear();
    for (size_t i = 0; i < polygon.size(); ++i) {
      const Vec2& a = polygon[i];
      const Vec2& b = polygon[(i + 1) % polygon.size()];
      if ((a.y() <= wy) != (b.y() <= wy)) xs.push_back(a.x() + (wy - a.y()) / (b.y() - a.y()) * (b.x() - a.x()));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int x0 = std::max(0, int(std::ceil((xs[k] - spec.origin_x) / cell - 0.5)));
      const int x1 = std::min(spec.width - 1, int(std::floor((xs[k + 1] - spec.origin_x) / cell - 0.5)));
      for (int x = x0; x <= x1; ++x) inside.at(x, y) = 1;
    }
  }
  const Grid<float> distance = DistanceTransform(inside);
  double max_d = 0, sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < inside.size(); ++i) {
    if (!inside.data[i]) continue;
    // The transform counts cells to the nearest outside cell; half a cell puts it on the outline.
    const double d = (double(distance.data[i]) - 0.5) * cell;
    max_d = std::max(max_d, d);
    sum += d;
    ++n;
  }
  return {std::max(0.0, max_d), n ? std::max(0.0, sum / double(n)) : 0.0};
}

// Boundary contact within one floor: for each room i of `rooms`, how much of
// its outline (in m) lies within contact_m of room j's outline, per j, and how
// much lies within contact_m of any other room.
struct FloorContact {
  std::vector<std::map<size_t, double>> length;  // [i][j], indexed by layout room
  std::vector<double> shared;                    // [i]
};

FloorContact ContactOnFloor(const BuildingLayout& layout, const std::vector<size_t>& rooms,
                            const std::vector<Box2>& bounds, const RoomShapeOptions& options) {
  const size_t n = layout.rooms.size();
  FloorContact contact{std::vector<std::map<size_t, double>>(n), std::vector<double>(n, 0.0)};
  for (const size_t i : rooms) {
    const Polygon2& p = layout.rooms[i].polygon;
    for (size_t e = 0; e < p.size(); ++e) {
      const Vec2& a = p[e];
      const Vec2& b = p[(e + 1) % p.size()];
      const double length = (b - a).norm();
      const int steps = std::max(1, int(std::ceil(length / options.sample_step_m)));
      const double piece = length / steps;
      for (int s = 0; s < steps; ++s) {
        const Vec2 q = a + (b - a) * ((s + 0.5) / steps);
        bool shared = false;
        for (const size_t j : rooms) {
          if (j == i) continue;
          const Box2& bj = bounds[j];
          if (q.x() < bj.min.x() - options.contact_m || q.x() > bj.max.x() + options.contact_m ||
              q.y() < bj.min.y() - options.contact_m || q.y() > bj.max.y() + options.contact_m) {
            continue;
          }
          if (DistanceToBoundary(layout.rooms[j].polygon, q) <= options.contact_m) {
            contact.length[i][j] += piece;
            shared = true;
          }
        }
        if (shared) contact.shared[i] += piece;
      }
    }
  }
  return contact;
}

std::map<int, std::vector<size_t>> RoomsByFloor(const BuildingLayout& layout) {
  std::map<int, std::vector<size_t>> by_floor;
  for (size_t i = 0; i < layout.rooms.size(); ++i) by_floor[layout.rooms[i].floor].push_back(i);
  return by_floor;
}

std::vector<Box2> RoomBounds(const BuildingLayout& layout) {
  std::vector<Box2> bounds;
  for (const RoomInfo& room : layout.rooms) bounds.push_back(Bounds(room.polygon));
  return bounds;
}

}  // namespace

std::vector<std::vector<size_t>> RoomNeighbours(const BuildingLayout& layout, const RoomShapeOptions& options) {
  options.Check();
  std::vector<std::vector<size_t>> neighbours(layout.rooms.size());
  const std::vector<Box2> bounds = RoomBounds(layout);
  for (const auto& [floor, rooms] : RoomsByFloor(layout)) {
    const FloorContact contact = ContactOnFloor(layout, rooms, bounds, options);
    for (const size_t i : rooms) {
      for (const auto& [j, length] : contact.length[i]) {
        if (length >= options.min_contact_m) neighbours[i].push_back(j);
      }
    }
  }
  return neighbours;
}

std::vector<std::string> RoomContextFeatureNames(const std::vector<std::string>& types) {
  std::vector<std::string> names;
  for (const auto& t : types) {
    for (const char* stat : {"neighbours_mean:", "neighbours_max:", "neighbours_sum:"}) names.push_back(stat + t);
  }
  return names;
}

bool ListsDoors(const BuildingLayout& layout) {
  return std::any_of(layout.doors.begin(), layout.doors.end(), [](const DoorInfo& d) { return !d.open; });
}

bool LayoutKnowsOpenings(const BuildingLayout& layout) {
  const auto said = layout.metadata.find("openings");
  if (said != layout.metadata.end() && said->is_string()) return said->get<std::string>() != "none";
  return ListsDoors(layout);
}

namespace {

// Per room, its doors to other rooms and to the outside, and whether the
// layout knows its doors.
void AddOpeningFeatures(const BuildingLayout& layout, std::vector<std::vector<double>>& features) {
  std::unordered_map<int, size_t> slot;
  for (size_t i = 0; i < layout.rooms.size(); ++i) slot[layout.rooms[i].id] = i;
  const double known = LayoutKnowsOpenings(layout) ? 1 : 0;
  for (auto& f : features) f[kOpeningsKnownFeature] = known;
  for (const DoorInfo& d : layout.doors) {
    for (const auto& [room, other] : {std::pair{d.room_a, d.room_b}, std::pair{d.room_b, d.room_a}}) {
      const auto it = slot.find(room);
      if (room == 0 || it == slot.end()) continue;
      std::vector<double>& f = features[it->second];
      if (!d.open) {
        f[other == 0 ? kDoorsOutsideFeature : kDoorsFeature] += 1;
      } else if (other != 0) {
        f[kOpenConnectionsFeature] += 1;
        f[kOpenWidthShareFeature] += d.width;  // divided by the perimeter below
      }
    }
  }
}

}  // namespace

std::vector<std::vector<double>> RoomShapeFeatures(const BuildingLayout& layout, const RoomShapeOptions& options) {
  options.Check();
  const size_t n = layout.rooms.size();
  std::vector<std::vector<double>> features(n, std::vector<double>(RoomShapeFeatureNames().size(), 0.0));
  AddOpeningFeatures(layout, features);
  std::vector<double> area(n), perimeter(n);
  const std::vector<Box2> bounds = RoomBounds(layout);
  for (size_t i = 0; i < n; ++i) {
    const Polygon2& p = layout.rooms[i].polygon;
    area[i] = Area(p);
    perimeter[i] = Perimeter(p);
  }
  for (const auto& [floor, rooms] : RoomsByFloor(layout)) {
    double floor_area = 0;
    Vec2 floor_centroid(0, 0);
    for (const size_t i : rooms) {
      floor_area += area[i];
      floor_centroid += area[i] * Centroid(layout.rooms[i].polygon);
    }
    if (floor_area > 0) floor_centroid /= floor_area;
    const FloorContact floor_contact = ContactOnFloor(layout, rooms, bounds, options);
    const auto& contact = floor_contact.length;
    const auto& shared_length = floor_contact.shared;
    std::vector<int> neighbours(n, 0);
    int most_neighbours = 0;
    for (const size_t i : rooms) {
      for (const auto& [j, length] : contact[i]) neighbours[i] += length >= options.min_contact_m ? 1 : 0;
      most_neighbours = std::max(most_neighbours, neighbours[i]);
    }
    std::vector<size_t> by_area = rooms;
    std::stable_sort(by_area.begin(), by_area.end(), [&](size_t a, size_t b) { return area[a] < area[b]; });
    for (size_t k = 0; k < by_area.size(); ++k) {
      const size_t i = by_area[k];
      features[i][11] = by_area.size() > 1 ? double(k) / double(by_area.size() - 1) : 0.5;
    }
    for (const size_t i : rooms) {
      const Polygon2& p = layout.rooms[i].polygon;
      std::vector<double>& f = features[i];
      const OrientedRect rect = MinAreaRect(p);
      const double long_side = 2 * rect.half_size.x(), short_side = 2 * rect.half_size.y();
      const auto [inscribed, half_width] = InsideDistances(p, options.raster_cell_m);
      double largest_neighbour = 0;
      for (const auto& [j, length] : contact[i]) {
        if (length >= options.min_contact_m) largest_neighbour = std::max(largest_neighbour, area[j]);
      }
      f[0] = area[i];
      f[1] = perimeter[i];
      f[2] = short_side;
      f[3] = long_side;
      f[4] = short_side > 1e-9 ? long_side / short_side : 0;
      f[5] = perimeter[i] > 0 ? 4 * M_PI * area[i] / (perimeter[i] * perimeter[i]) : 0;
      f[6] = long_side * short_side > 1e-12 ? area[i] / (long_side * short_side) : 0;
      f[7] = inscribed;
      f[8] = half_width;
      f[9] = neighbours[i];
      f[10] = perimeter[i] > 0 ? std::min(1.0, shared_length[i] / perimeter[i]) : 0;
      f[12] = floor_area > 0 ? area[i] / floor_area : 0;
      f[13] = double(rooms.size());
      f[14] = area[i] > 0 ? largest_neighbour / area[i] : 0;
      f[15] = floor_area > 0 ? (Centroid(p) - floor_centroid).norm() / std::sqrt(floor_area) : 0;
      f[16] = most_neighbours > 0 ? double(neighbours[i]) / most_neighbours : 0;
      f[kOpenWidthShareFeature] = perimeter[i] > 0 ? std::min(1.0, f[kOpenWidthShareFeature] / perimeter[i]) : 0;
    }
  }
  return features;
}

namespace {

// FNV-1a, 64 bits: a file's identity, not a security measure.
std::string HashHex(const std::string& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof(out), "%016llx", static_cast<unsigned long long>(h));
  return out;
}

}  // namespace

RoomShapePrior::Model RoomShapePrior::ParseModel(const json& stage, const std::vector<std::string>& known,
                                                 size_t classes) {
  Model m;
  const auto names = stage.at("features").get<std::vector<std::string>>();
  for (const auto& name : names) {
    const auto it = std::find(known.begin(), known.end(), name);
    Require(it != known.end(), "unknown feature '" + name + "'");
    m.feature_index.push_back(int(it - known.begin()));
  }
  const auto transform = stage.value("transform", std::vector<std::string>(names.size(), "none"));
  Require(transform.size() == names.size(), "one transform per feature");
  for (const auto& t : transform) {
    Require(t == "none" || t == "log1p", "unknown transform '" + t + "'");
    m.log1p.push_back(t == "log1p");
  }
  const size_t inputs = names.size();
  const json& model = stage.at("model");
  const std::string kind = model.at("kind").get<std::string>();
  if (kind == "gradient_boosted_trees") {
    m.trees = true;
    m.learning_rate = model.at("learning_rate").get<double>();
    m.init = model.at("init").get<std::vector<double>>();
    Require(m.init.size() == classes, "one initial score per type");
    for (const json& t : model.at("trees")) {
      Tree tree;
      tree.cls = t.at("class").get<int>();
      tree.feature = t.at("feature").get<std::vector<int>>();
      tree.left = t.at("left").get<std::vector<int>>();
      tree.right = t.at("right").get<std::vector<int>>();
      tree.threshold = t.at("threshold").get<std::vector<double>>();
      tree.value = t.at("value").get<std::vector<double>>();
      const size_t nodes = tree.feature.size();
      Require(nodes > 0 && tree.left.size() == nodes && tree.right.size() == nodes && tree.threshold.size() == nodes &&
                  tree.value.size() == nodes,
              "a tree's node arrays differ in length");
      Require(tree.cls >= 0 && size_t(tree.cls) < classes, "a tree's class is out of range");
      for (size_t k = 0; k < nodes; ++k) {
        if (tree.left[k] < 0) continue;  // leaf
        // Children come after their parent, so evaluation cannot loop.
        Require(size_t(tree.left[k]) < nodes && size_t(tree.right[k]) < nodes && tree.left[k] > int(k) &&
                    tree.right[k] > int(k),
                "a tree's child index is out of range");
        Require(tree.feature[k] >= 0 && size_t(tree.feature[k]) < inputs, "a tree's feature is out of range");
      }
      m.forest.push_back(std::move(tree));
    }
  } else if (kind == "logistic") {
    m.trees = false;
    m.mean = model.at("mean").get<std::vector<double>>();
    m.scale = model.at("scale").get<std::vector<double>>();
    m.intercept = model.at("intercept").get<std::vector<double>>();
    m.coef = model.at("coef").get<std::vector<std::vector<double>>>();
    Require(m.mean.size() == inputs && m.scale.size() == inputs, "one mean and scale per feature");
    Require(m.intercept.size() == classes && m.coef.size() == classes, "one intercept and row per type");
    for (const auto& row : m.coef) Require(row.size() == inputs, "one coefficient per feature");
    for (const double v : m.scale) Require(v > 0, "scales must be positive");
  } else {
    throw Error("unknown model kind '" + kind + "'");
  }
  return m;
}

RoomShapePrior RoomShapePrior::Load(const std::filesystem::path& path) {
  RoomShapePrior prior;
  try {
    const std::string bytes = ReadFileToString(path, size_t(1) << 27);
    const json doc = json::parse(bytes);
    if (doc.value("format", "") != "openplace-room-shape-prior") throw Error("not an openplace room-shape prior");
    prior.types_ = doc.at("types").get<std::vector<std::string>>();
    Require(prior.types_.size() >= 2, "a prior needs at least two types");
    const size_t classes = prior.types_.size();
    // The file's top level is the first stage; "context" has the same keys.
    prior.stage_ = ParseModel(doc, RoomShapeFeatureNames(), classes);
    if (doc.contains("openings")) prior.openings_ = ParseModel(doc.at("openings"), RoomShapeFeatureNames(), classes);
    if (doc.contains("context")) {
      std::vector<std::string> known = RoomShapeFeatureNames();
      for (auto& name : RoomContextFeatureNames(prior.types_)) known.push_back(std::move(name));
      prior.context_ = ParseModel(doc.at("context"), known, classes);
    }
    prior.identity_ = "room_shape/" + HashHex(bytes);
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(path.string(), std::string("bad room-shape prior: ") + e.what());
  }
  return prior;
}

std::vector<double> RoomShapePrior::Model::Probabilities(const std::vector<double>& inputs) const {
  std::vector<double> x(feature_index.size());
  for (size_t j = 0; j < x.size(); ++j) {
    const double v = inputs[size_t(feature_index[j])];
    x[j] = log1p[j] ? std::log1p(std::max(0.0, v)) : v;
  }
  const size_t classes = trees ? init.size() : intercept.size();
  std::vector<double> raw(classes, 0.0);
  if (trees) {
    std::vector<double> sum(classes, 0.0);
    for (const Tree& tree : forest) {
      int node = 0;
      // scikit-learn compares float32 features with float64 thresholds.
      while (tree.left[size_t(node)] >= 0) {
        const double v = double(float(x[size_t(tree.feature[size_t(node)])]));
        node = v <= tree.threshold[size_t(node)] ? tree.left[size_t(node)] : tree.right[size_t(node)];
      }
      sum[size_t(tree.cls)] += tree.value[size_t(node)];
    }
    for (size_t k = 0; k < classes; ++k) raw[k] = init[k] + learning_rate * sum[k];
  } else {
    for (size_t k = 0; k < classes; ++k) {
      raw[k] = intercept[k];
      for (size_t j = 0; j < x.size(); ++j) raw[k] += coef[k][j] * (x[j] - mean[j]) / scale[j];
    }
  }
  SoftmaxInPlace(raw);
  return raw;
}

std::vector<double> RoomShapePrior::Probabilities(const std::vector<double>& features) const {
  Require(features.size() == RoomShapeFeatureNames().size(), "room shape: wrong number of features");
  if (openings_ && features[kOpeningsKnownFeature] > 0.5) return openings_->Probabilities(features);
  return stage_.Probabilities(features);
}

std::vector<std::vector<double>> RoomShapePrior::RoomProbabilities(
    const std::vector<std::vector<double>>& features, const std::vector<std::vector<size_t>>& neighbours) const {
  Require(neighbours.size() == features.size(), "room shape: one neighbour list per room");
  std::vector<std::vector<double>> first;
  for (const auto& f : features) first.push_back(Probabilities(f));
  if (!context_) return first;
  const size_t classes = types_.size();
  std::vector<std::vector<double>> out;
  for (size_t i = 0; i < features.size(); ++i) {
    // Inputs: the room's features, then per type the mean, largest and sum
    // of its neighbours' first-stage probabilities (RoomContextFeatureNames).
    std::vector<double> inputs = features[i];
    std::vector<double> mean(classes, 0.0), largest(classes, 0.0), sum(classes, 0.0);
    for (const size_t j : neighbours[i]) {
      Require(j < features.size() && j != i, "room shape: a neighbour index is out of range");
      for (size_t k = 0; k < classes; ++k) {
        sum[k] += first[j][k];
        largest[k] = std::max(largest[k], first[j][k]);
      }
    }
    for (size_t k = 0; k < classes; ++k) {
      mean[k] = neighbours[i].empty() ? 0.0 : sum[k] / double(neighbours[i].size());
      inputs.insert(inputs.end(), {mean[k], largest[k], sum[k]});
    }
    out.push_back(context_->Probabilities(inputs));
  }
  return out;
}

std::vector<std::vector<double>> RoomShapePrior::RoomProbabilities(const BuildingLayout& layout,
                                                                   const RoomShapeOptions& options) const {
  // Only a context stage reads the neighbours.
  return RoomProbabilities(
      RoomShapeFeatures(layout, options),
      has_context() ? RoomNeighbours(layout, options) : std::vector<std::vector<size_t>>(layout.rooms.size()));
}

}  // namespace openplace
