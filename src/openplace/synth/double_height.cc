#include "openplace/synth/double_height.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "openplace/geometry/polygon.h"
#include "openplace/util/error.h"

namespace openplace::synth {
namespace {

constexpr double kMinPieceAreaM2 = 1.5;
constexpr double kMinPieceWidthM = 1.0;

// The ground-floor room to raise: a rectangle, or an L (a rectangle with a
// small room cut out of one corner), reaching from the building's edge to the
// corridor, so that the storey above keeps rooms only beside it in the same
// strip; the living room first, else the largest; nullptr when none fits.
// Over the corner room of an L the storey above has no room either: a pocket
// that neither storey's scanner reaches.
const RoomInfo* PickRoom(const BuildingLayout& layout, int ground) {
  const RoomInfo* corridor = nullptr;
  Box2 building{{1e300, 1e300}, {-1e300, -1e300}};
  std::set<int> open_rooms;
  for (const DoorInfo& d : layout.doors) {
    if (d.open) open_rooms.insert({d.room_a, d.room_b});
  }
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor != ground) continue;
    if (r.type == "corridor") corridor = &r;
    const Box2 b = Bounds(r.polygon);
    building.min = building.min.cwiseMin(b.min);
    building.max = building.max.cwiseMax(b.max);
  }
  if (corridor == nullptr) return nullptr;
  const Box2 hall = Bounds(corridor->polygon);
  const RoomInfo* best = nullptr;
  const auto rank = [](const RoomInfo& r) { return (r.type == "living room" ? 1e6 : 0.0) + Area(r.polygon); };
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor != ground || &r == corridor || open_rooms.count(r.id) || Simplified(r.polygon).size() > 6) continue;
    const Box2 b = Bounds(r.polygon);
    const bool low_strip = std::abs(b.min.y() - building.min.y()) < 1e-6 && std::abs(b.max.y() - hall.min.y()) < 1e-6;
    const bool high_strip = std::abs(b.min.y() - hall.max.y()) < 1e-6 && std::abs(b.max.y() - building.max.y()) < 1e-6;
    if ((!low_strip && !high_strip) || b.Width() < 2.5) continue;
    if (best == nullptr || rank(r) > rank(*best)) best = &r;
  }
  return best;
}

// The pieces of `polygon` left and right of [x0, x1] that are large enough
// to be rooms.
std::vector<Polygon2> PiecesBeside(const Polygon2& polygon, double x0, double x1) {
  std::vector<Polygon2> pieces;
  for (const Polygon2& piece :
       {ClipToHalfPlane(polygon, Vec2(x0, 0), Vec2(-1, 0)), ClipToHalfPlane(polygon, Vec2(x1, 0), Vec2(1, 0))}) {
    if (piece.empty() || Area(piece) < kMinPieceAreaM2) continue;
    const Box2 b = Bounds(piece);
    if (std::min(b.Width(), b.Height()) >= kMinPieceWidthM) pieces.push_back(piece);
  }
  return pieces;
}

}  // namespace

int AddDoubleHeightRoom(BuildingLayout& layout, const FloorPlanOptions& plan, Rng& rng) {
  if (layout.floors.size() < 2) return 0;
  const int ground = layout.floors[0].index, above = layout.floors[1].index;
  const RoomInfo* picked = PickRoom(layout, ground);
  if (picked == nullptr) return 0;
  const BuildingLayout before = layout;
  const int id = picked->id;
  const Box2 void_box = Bounds(picked->polygon);
  int next_id = 1;
  for (const RoomInfo& r : layout.rooms) next_id = std::max(next_id, r.id + 1);
  // Cut the rooms of the storey above back to either side of the void.
  std::set<int> changed;
  std::vector<RoomInfo> rooms;
  for (RoomInfo& r : layout.rooms) {
    const Box2 b = Bounds(r.polygon);
    const bool over = r.floor == above &&
                      std::min(b.max.x(), void_box.max.x()) - std::max(b.min.x(), void_box.min.x()) > 1e-6 &&
                      std::min(b.max.y(), void_box.max.y()) - std::max(b.min.y(), void_box.min.y()) > 1e-6;
    if (!over) {
      rooms.push_back(std::move(r));
      continue;
    }
    changed.insert(r.id);
    bool first = true;
    for (Polygon2& piece : PiecesBeside(r.polygon, void_box.min.x(), void_box.max.x())) {
      RoomInfo cut = r;
      cut.polygon = std::move(piece);
      if (!first) cut.id = next_id++;
      changed.insert(cut.id);
      rooms.push_back(std::move(cut));
      first = false;
    }
  }
  layout.rooms = std::move(rooms);
  for (RoomInfo& r : layout.rooms) {
    if (r.id == id) r.z_ceiling = layout.floors[1].z_ceiling;
  }
  // Doors of the rooms cut are drawn again; windows stay where their wall does.
  std::erase_if(layout.doors, [&](const DoorInfo& d) {
    return d.floor == above && (changed.count(d.room_a) || changed.count(d.room_b));
  });
  std::vector<WindowInfo> windows;
  for (WindowInfo w : layout.windows) {
    if (w.floor == above && changed.count(w.room)) {
      w.room = 0;
      for (const RoomInfo& r : layout.rooms) {
        if (r.floor == above && changed.count(r.id) && DistanceToBoundary(r.polygon, w.position) < 0.05) w.room = r.id;
      }
      if (w.room == 0) continue;
    }
    windows.push_back(w);
  }
  layout.windows = std::move(windows);
  try {
    AddConnectingDoors(layout, plan, rng);
  } catch (const Error&) {
    layout = before;  // a piece no door can reach: leave the building as it was
    return 0;
  }
  return id;
}

}  // namespace openplace::synth
