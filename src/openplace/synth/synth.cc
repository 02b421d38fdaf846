#include "openplace/synth/synth.h"

#include <algorithm>
#include <set>

#include "openplace/io/ply.h"
#include "openplace/io/read.h"
#include "openplace/synth/catalogue.h"
#include "openplace/synth/double_height.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/version.h"

namespace openplace::synth {

void SynthOptions::Check() const {
  sampling.Check();
  Require(interior_wall_thickness_m < 0 || (interior_wall_thickness_m >= 0.05 && interior_wall_thickness_m <= 0.5),
          "interior wall thickness must be in [0.05, 0.5] m");
  Require(corner_chamfer_m >= 0 && corner_chamfer_m <= 3, "corner chamfer must be in [0, 3] m");
  Require(corner_arc_m >= 0 && corner_arc_m <= 4, "corner arc radius must be in [0, 4] m");
  Require(corner_chamfer_m == 0 || corner_arc_m == 0, "corners are either chamfered or rounded, not both");
  Require(wall_cavity_m >= 0 && wall_cavity_m <= 0.4, "wall cavity must be in [0, 0.4] m");
  Require(upper_floor_share > 0.2 && upper_floor_share <= 1.0, "upper floor share must be in (0.2, 1]");
  Require(exterior_wall_thickness_m < 0 || (exterior_wall_thickness_m >= 0.05 && exterior_wall_thickness_m <= 0.6),
          "exterior wall thickness must be in [0.05, 0.6] m");
}

namespace {

// Gives a layout read from a file what the scene needs: floors, a room type
// and reachability.
void CompleteLayout(BuildingLayout& layout, const FloorPlanOptions& plan, Rng& rng) {
  Require(!layout.rooms.empty(), "layout has no rooms");
  // Scans are float32: far from the origin their points would lose the
  // centimetres (steps of 8 mm at 10^5 m), and huge rooms would need more
  // points than any scan.
  for (const RoomInfo& r : layout.rooms) {
    for (const Vec2& v : r.polygon) {
      Require(std::abs(v.x()) <= 1e5 && std::abs(v.y()) <= 1e5,
              "layout room " + std::to_string(r.id) +
                  " lies more than 100 km from the origin; synth needs the layout "
                  "re-centred near (0, 0)");
    }
    Require(Area(r.polygon) <= 1e6, "layout room " + std::to_string(r.id) + " is larger than 1 km^2");
  }
  std::set<int> floor_ids;
  for (const RoomInfo& r : layout.rooms) floor_ids.insert(r.floor);
  for (int f : floor_ids) {
    if (layout.FindFloor(f) == nullptr) {
      Require(f >= 0 && f < 64, "layout floor index must be 0 to 63");
      const double z = f * 3.0;
      layout.floors.push_back({f, z, z + 2.7, {}});
      Log(LogLevel::kInfo, "layout gives no heights for floor ", f, "; using z ", z, " to ", z + 2.7, " m");
    }
  }
  std::sort(layout.floors.begin(), layout.floors.end(),
            [](const FloorInfo& a, const FloorInfo& b) { return a.index < b.index; });
  for (RoomInfo& r : layout.rooms) {
    if (r.type.empty()) r.type = "room";
    MakeCounterClockwise(r.polygon);
  }
  const size_t before = layout.doors.size();
  FloorPlanOptions doors = plan;
  doors.door_height_m = std::min(plan.door_height_m, 2.05);
  try {
    AddConnectingDoors(layout, doors, rng, 1.0);
  } catch (const Error& e) {
    Log(LogLevel::kWarning, "layout: ", e.what(), "; that room is left without a door");
  }
  if (layout.doors.size() > before) {
    Log(LogLevel::kInfo, "layout: added ", layout.doors.size() - before, " doors so that every room is reachable");
  }
}

// Floors above the first keep the rooms in the first `share` of the
// building's extent along x; doors and windows of removed rooms go too.
void ShrinkUpperFloors(BuildingLayout& layout, double share) {
  if (share >= 1.0 || layout.rooms.empty()) return;
  double lo = 1e300, hi = -1e300;
  for (const RoomInfo& r : layout.rooms) {
    for (const Vec2& v : r.polygon) lo = std::min(lo, v.x()), hi = std::max(hi, v.x());
  }
  const int ground = layout.floors.empty() ? 0 : layout.floors.front().index;
  const double cut = lo + share * (hi - lo);
  std::set<int> removed;
  std::vector<RoomInfo> kept;
  for (RoomInfo& r : layout.rooms) {
    if (r.floor != ground && Centroid(r.polygon).x() > cut) {
      removed.insert(r.id);
    } else {
      kept.push_back(std::move(r));
    }
  }
  layout.rooms = std::move(kept);
  std::vector<DoorInfo> doors;
  for (const DoorInfo& d : layout.doors) {
    if (removed.count(d.room_a) || removed.count(d.room_b)) continue;
    doors.push_back(d);
  }
  layout.doors = std::move(doors);
  std::vector<WindowInfo> windows;
  for (const WindowInfo& w : layout.windows) {
    if (!removed.count(w.room)) windows.push_back(w);
  }
  layout.windows = std::move(windows);
}

// Each floor's four bounding-box corners: the room vertex there is replaced
// by a cut, `d` along its edges, when both edges are long enough: a straight
// one (chamfer, `arc_pieces` 1) or a quarter circle of radius d in
// `arc_pieces` straight pieces, tangent to both edges.
void CutCorners(BuildingLayout& layout, double d, int arc_pieces) {
  if (d <= 0) return;
  for (const FloorInfo& floor : layout.floors) {
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor != floor.index) continue;
      for (const Vec2& v : r.polygon) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    }
    const Vec2 corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
    for (RoomInfo& r : layout.rooms) {
      if (r.floor != floor.index) continue;
      Polygon2 out;
      const size_t n = r.polygon.size();
      for (size_t i = 0; i < n; ++i) {
        const Vec2 v = r.polygon[i], prev = r.polygon[(i + n - 1) % n], next = r.polygon[(i + 1) % n];
        bool corner = false;
        for (const Vec2& c : corners) corner |= (v - c).norm() < 1e-6;
        if (!corner || (prev - v).norm() < d + 0.5 || (next - v).norm() < d + 0.5) {
          out.push_back(v);
          continue;
        }
        // a, b: unit vectors along the two edges (at right angles: a box
        // corner); the arc's centre is d along both, and it runs from the
        // point on the edge towards prev to the one towards next.
        const Vec2 a = (prev - v).normalized(), b = (next - v).normalized();
        const Vec2 centre = v + d * (a + b);
        for (int k = 0; k <= arc_pieces; ++k) {
          const double t = 0.5 * 3.14159265358979323846 * k / arc_pieces;
          out.push_back(arc_pieces == 1 ? (k == 0 ? Vec2(v + a * d) : Vec2(v + b * d))
                                        : Vec2(centre - d * (std::cos(t) * b + std::sin(t) * a)));
        }
      }
      r.polygon = std::move(out);
    }
  }
}

void AddStairs(BuildingLayout& layout) {
  if (layout.floors.empty()) return;
  const FloorInfo& ground = layout.floors.front();
  const RoomInfo* room = nullptr;
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor != ground.index) continue;
    const bool corridor = r.type == "corridor", best_corridor = room && room->type == "corridor";
    if (!room || corridor > best_corridor || (corridor == best_corridor && Area(r.polygon) > Area(room->polygon)))
      room = &r;
  }
  if (!room) return;
  const Box2 box = Bounds(room->polygon);
  const Vec2 size = box.max - box.min;
  const bool along_x = size.x() >= size.y();
  const double run = along_x ? size.x() : size.y(), across = along_x ? size.y() : size.x();
  const double rise = 0.18, going = 0.28, width = std::min(1.0, 0.45 * across);
  const double storey = ground.z_ceiling - ground.z_floor;
  const int steps =
      std::min(static_cast<int>(std::floor((storey - 0.3) / rise)), static_cast<int>((run - 0.6) / going));
  int next_id = 1;
  for (const ObjectInfo& o : layout.objects) next_id = std::max(next_id, o.id + 1);
  for (int i = 0; i < steps; ++i) {
    ObjectInfo step;
    step.id = next_id++;
    step.room = room->id;
    step.category = "stairs";
    const double h = (i + 1) * rise;
    // Against one long side, starting 0.3 m from one end.
    const double along = 0.3 + (i + 0.5) * going, side = 0.15 + 0.5 * width;
    step.center = along_x ? Eigen::Vector3d(box.min.x() + along, box.min.y() + side, ground.z_floor + 0.5 * h)
                          : Eigen::Vector3d(box.min.x() + side, box.min.y() + along, ground.z_floor + 0.5 * h);
    step.size = Eigen::Vector3d(going, width, h);
    step.yaw = along_x ? 0.0 : 1.5707963267948966;
    layout.objects.push_back(step);
  }
}

void AddKitchenCounters(BuildingLayout& layout) {
  int next_id = 1;
  for (const ObjectInfo& o : layout.objects) next_id = std::max(next_id, o.id + 1);
  for (const DoorInfo& d : layout.doors) {
    if (!d.open) continue;
    const RoomInfo* a = layout.FindRoom(d.room_a);
    const RoomInfo* b = layout.FindRoom(d.room_b);
    if (!a || !b || (a->type != "kitchen" && b->type != "kitchen")) continue;
    const RoomInfo* kitchen = a->type == "kitchen" ? a : b;
    // The opening lies on a shared wall; its direction is the one along which
    // the opening's centre sits on the kitchen's bounding box edge.
    const Box2 box = Bounds(kitchen->polygon);
    const bool vertical_wall =
        std::min(std::abs(d.position.x() - box.min.x()), std::abs(d.position.x() - box.max.x())) <
        std::min(std::abs(d.position.y() - box.min.y()), std::abs(d.position.y() - box.max.y()));
    const Vec2 centre = Centroid(kitchen->polygon);
    const Vec2 inward =
        vertical_wall ? Vec2(centre.x() > d.position.x() ? 1 : -1, 0) : Vec2(0, centre.y() > d.position.y() ? 1 : -1);
    ObjectInfo counter;
    counter.id = next_id++;
    counter.room = kitchen->id;
    counter.category = "counter";
    const Vec2 at = d.position + inward * 0.45;
    const FloorInfo* floor = layout.FindFloor(kitchen->floor);
    const double z0 = floor ? floor->z_floor : 0.0;
    counter.center = Eigen::Vector3d(at.x(), at.y(), z0 + 0.45);
    counter.size = Eigen::Vector3d(std::max(0.6, 0.7 * d.width), 0.6, 0.9);
    counter.yaw = vertical_wall ? 1.5707963267948966 : 0.0;
    layout.objects.push_back(counter);
  }
}

}  // namespace

SynthResult Synthesize(const SynthOptions& options, const BuildingLayout* layout_in) {
  options.Check();
  SynthResult result;
  Rng plan_rng(DeriveSeed(options.seed, 1));
  if (layout_in == nullptr) {
    result.truth = GenerateFloorPlan(options.plan, plan_rng);
    if (options.double_height_room) {
      Require(options.plan.floors >= 2, "a double-height room needs at least 2 floors");
      Rng room_rng(DeriveSeed(options.seed, 6));
      const int id = AddDoubleHeightRoom(result.truth, options.plan, room_rng);
      if (id == 0) Log(LogLevel::kWarning, "no ground-floor room can rise through the storey above; none is made");
      result.truth.metadata["double_height_room"] = id;
    }
    ShrinkUpperFloors(result.truth, options.upper_floor_share);
    CutCorners(result.truth, options.corner_chamfer_m, 1);
    CutCorners(result.truth, options.corner_arc_m, 16);
  } else {
    result.truth = *layout_in;
    CompleteLayout(result.truth, options.plan, plan_rng);
    if (result.truth.windows.empty()) AddWindows(result.truth, plan_rng);
  }
  Rng wall_rng(DeriveSeed(options.seed, 2));
  SceneOptions& scene_options = result.scene_options;
  scene_options.interior_wall_thickness_m =
      options.interior_wall_thickness_m > 0 ? options.interior_wall_thickness_m : wall_rng.Uniform(0.1, 0.18);
  scene_options.exterior_wall_thickness_m =
      options.exterior_wall_thickness_m > 0 ? options.exterior_wall_thickness_m : wall_rng.Uniform(0.2, 0.3);
  scene_options.ceiling = options.ceiling;
  scene_options.wall_cavity_m = options.wall_cavity_m;
  // Layouts without objects are furnished by room type; imported plans that
  // list some fixtures ask for the rooms without any to be furnished too.
  const bool furnish_missing = result.truth.metadata.is_object() &&
                               result.truth.metadata.value("furnish", std::string()) == "rooms without objects";
  if (!result.truth.objects_given || furnish_missing) {
    FurnishOptions furnish;
    furnish.wall_half_thickness_m =
        0.5 * std::max(scene_options.interior_wall_thickness_m, scene_options.exterior_wall_thickness_m);
    Rng furnish_rng(DeriveSeed(options.seed, 3));
    FurnishRooms(result.truth, furnish, furnish_rng);
  }
  if (options.stairs) AddStairs(result.truth);
  if (options.kitchen_counter) AddKitchenCounters(result.truth);
  ReportProgress(options.sampling.progress, "building scene", 0.0);
  const Scene scene = BuildScene(result.truth, scene_options, DeriveSeed(options.seed, 4));
  result.cloud = SampleScene(scene, result.truth, options.sampling, DeriveSeed(options.seed, 5));
  result.cloud.class_names = scene.class_names;
  result.truth.metadata["generator"] = "openplace synth " + std::string(kVersion);
  result.truth.metadata["seed"] = options.seed;
  result.truth.metadata["sampling"] = options.sampling.mode == SamplingMode::kScanner ? "scanner" : "uniform";
  result.truth.metadata["points"] = result.cloud.size();
  result.truth.metadata["interior_wall_thickness_m"] =
      std::round(scene_options.interior_wall_thickness_m * 1000) / 1000;
  result.truth.metadata["exterior_wall_thickness_m"] =
      std::round(scene_options.exterior_wall_thickness_m * 1000) / 1000;
  result.truth.metadata["ceiling"] = options.ceiling;
  if (options.upper_floor_share < 1.0) result.truth.metadata["upper_floor_share"] = options.upper_floor_share;
  if (options.stairs) result.truth.metadata["stairs"] = true;
  if (options.kitchen_counter) result.truth.metadata["kitchen_counter"] = true;
  if (options.corner_chamfer_m > 0) result.truth.metadata["corner_chamfer_m"] = options.corner_chamfer_m;
  if (options.corner_arc_m > 0) result.truth.metadata["corner_arc_m"] = options.corner_arc_m;
  if (options.wall_cavity_m > 0) result.truth.metadata["wall_cavity_m"] = options.wall_cavity_m;
  return result;
}

void WriteSynthOutput(const std::filesystem::path& dir, const SynthResult& result) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw FileError(dir.string(), "cannot create directory: " + error.message());
  WritePly(dir / "scan.ply", result.cloud);
  WriteClassNames(dir / "scan.labels.json", result.cloud.class_names);
  BuildingLayout truth = result.truth;
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [id, name] : result.cloud.class_names) classes[std::to_string(id)] = name;
  truth.metadata["classes"] = classes;
  WriteLayout(dir / "truth.json", truth);
}

}  // namespace openplace::synth
