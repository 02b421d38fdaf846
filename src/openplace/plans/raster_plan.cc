#include "openplace/plans/raster_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "openplace/geometry/polygon.h"
#include "openplace/segment/components.h"
#include "openplace/segment/polygonize.h"
#include "openplace/util/error.h"

namespace openplace {

void RasterPlanOptions::Check() const {
  Require(min_room_area_m2 >= 0, "import: min room area must be >= 0");
  Require(wall_growth_m >= 0 && wall_growth_m < 5, "import: wall growth must be in [0, 5) m");
  Require(polygon_tolerance_m >= 0 && polygon_tolerance_m < 1, "import: polygon tolerance must be in [0, 1) m");
  Require(split_around_min_m2 >= 0, "import: split-around area must be >= 0");
  Require(min_open_boundary_m >= 0, "import: the shortest open boundary must be >= 0 m");
}

// 4-connected pieces of equal non-zero keys.
LabelGrid ComponentsByKey(const Grid<int32_t>& key, int* count) {
  return LabelComponents(
      key.spec, Connectivity::kFour, [&](int x, int y) { return key.at(x, y) != 0; },
      [&](int x, int y, int nx, int ny) { return key.at(x, y) == key.at(nx, ny); }, count);
}

int RoomAt(const LabelGrid& rooms, const Vec2& p) {
  const int x = rooms.spec.CellX(p.x()), y = rooms.spec.CellY(p.y());
  return rooms.spec.Contains(x, y) ? rooms.at(x, y) : 0;
}

namespace {

// Small regions become wall (slivers, pillars' insides, drawing noise); returns how many.
int DropSmallRegions(LabelGrid& rooms, Grid<uint8_t>& wall, double min_room_area_m2) {
  std::map<int, size_t> cells;
  for (const int32_t id : rooms.data)
    if (id) ++cells[id];
  const size_t min_cells = size_t(std::ceil(min_room_area_m2 / rooms.spec.CellArea()));
  for (size_t c = 0; c < rooms.size(); ++c) {
    const int32_t id = rooms.data[c];
    if (id && cells[id] < min_cells) {
      rooms.data[c] = 0;
      wall.data[c] = 1;
    }
  }
  int dropped = 0;
  for (const auto& [id, n] : cells) dropped += n < min_cells ? 1 : 0;
  return dropped;
}

// Multi-source BFS from the rooms into wall cells, up to wall_growth_m: every
// wall cell goes to the nearest room (ties to the first reached, in scan
// order, so the result is deterministic). The outside (free cells of no room)
// competes too, so an exterior wall splits at its middle like an interior
// one: rooms end at wall centre lines.
void SplitWallsBetweenRooms(LabelGrid& rooms, const Grid<uint8_t>& wall, double wall_growth_m) {
  constexpr int32_t kOutside = -1;
  for (size_t c = 0; c < rooms.size(); ++c) {
    if (!rooms.data[c] && !wall.data[c]) rooms.data[c] = kOutside;
  }
  GrowLabels(rooms, NeighbourOffsets(Connectivity::kFour), int(std::ceil(wall_growth_m / rooms.spec.cell_m)),
             [&](size_t n) { return wall.data[n] != 0; });
  for (int32_t& v : rooms.data)
    if (v == kOutside) v = 0;
}

// Breaks diagonal pinches (two cells of a room that touch only at a corner),
// whose outline would touch itself: the cell of the pair with fewer same-room
// neighbours is given up.
void BreakDiagonalPinches(LabelGrid& rooms) {
  const GridSpec& spec = rooms.spec;
  const auto same = [&](int x, int y, int32_t id) { return spec.Contains(x, y) && rooms.at(x, y) == id; };
  for (bool again = true; again;) {
    again = false;
    for (int y = 0; y + 1 < spec.height; ++y) {
      for (int x = 0; x + 1 < spec.width; ++x) {
        const int32_t a = rooms.at(x, y), b = rooms.at(x + 1, y), c = rooms.at(x, y + 1), d = rooms.at(x + 1, y + 1);
        int px = -1, py = -1, qx = -1, qy = -1;
        if (a && a == d && b != a && c != a)
          px = x, py = y, qx = x + 1, qy = y + 1;
        else if (b && b == c && a != b && d != b)
          px = x + 1, py = y, qx = x, qy = y + 1;
        if (px < 0) continue;
        const int32_t id = rooms.at(px, py);
        const auto degree = [&](int cx, int cy) {
          return int(same(cx + 1, cy, id)) + same(cx - 1, cy, id) + same(cx, cy + 1, id) + same(cx, cy - 1, id);
        };
        if (degree(qx, qy) < degree(px, py)) std::swap(px, qx), std::swap(py, qy);
        rooms.at(px, py) = 0;
        again = true;
      }
    }
  }
}

// The rooms while enclosures are resolved: labels, types per id, the ids in
// use, and the pieces of split rooms that stay open to each other.
struct PlanRooms {
  LabelGrid rooms;
  std::map<int, std::vector<std::string>> types;
  std::set<int> ids;
  int next_id = 0;
  std::set<std::pair<int, int>> open_pairs;  // by (pre-renumbering) id
};

// Splits room `outer`, whose polygon (rasterised as `fill`) encloses other
// rooms' cells, along the column or row (whichever is narrower) through the
// enclosed cells' centre, into simply connected pieces joined by open
// connections. False when the enclosed part is too small or the cut leaves one piece.
bool SplitAround(PlanRooms& plan, int outer, const LabelGrid& fill, const RasterPlanOptions& options) {
  const GridSpec& spec = plan.rooms.spec;
  LabelGrid& rooms = plan.rooms;
  double sx = 0, sy = 0;
  size_t hole = 0;
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (fill.at(x, y) && rooms.at(x, y) != outer) sx += x, sy += y, ++hole;
    }
  }
  if (hole == 0 || hole * spec.CellArea() < options.split_around_min_m2) return false;
  const int cx = int(std::lround(sx / hole)), cy = int(std::lround(sy / hole));
  // Cut where the room is narrowest: the column through the centre or the row.
  int column = 0, row = 0;
  for (int y = 0; y < spec.height; ++y) column += rooms.at(cx, y) == outer;
  for (int x = 0; x < spec.width; ++x) row += rooms.at(x, cy) == outer;
  const bool vertical = column <= row;
  Grid<int32_t> side(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (rooms.at(x, y) == outer) side.at(x, y) = 1 + ((vertical ? x >= cx : y >= cy) ? 1 : 0);
    }
  }
  int count = 0;
  const LabelGrid pieces = ComponentsByKey(side, &count);
  if (count < 2) return false;
  std::vector<int> id_of(size_t(count) + 1, 0);
  id_of[1] = outer;
  for (int k = 2; k <= count; ++k) {
    id_of[size_t(k)] = ++plan.next_id;
    plan.types[plan.next_id] = plan.types[outer];
    plan.ids.insert(plan.next_id);
  }
  for (size_t c = 0; c < pieces.size(); ++c) {
    if (pieces.data[c]) rooms.data[c] = id_of[size_t(pieces.data[c])];
  }
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const int a = pieces.at(x, y);
      if (!a) continue;
      for (const auto& [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
        if (!spec.Contains(nx, ny)) continue;
        const int b = pieces.at(nx, ny);
        if (b && b != a) plan.open_pairs.insert(std::minmax(id_of[size_t(a)], id_of[size_t(b)]));
      }
    }
  }
  return true;
}

// Traces the rooms; a room whose outline encloses other rooms' cells (a
// corridor ring around a block of offices) would overlap them, and a layout
// polygon has no holes: the surrounding room is split (SplitAround), or, when
// it cannot be, the enclosed room merged into it. Merging always instead lost
// a third of the ipa ground-truth rooms. Repeats until no room encloses
// another; returns the polygons by id.
std::map<int, Polygon2> ResolveEnclosures(PlanRooms& plan, const RasterPlanOptions& options, RasterPlanResult& result) {
  const GridSpec& spec = plan.rooms.spec;
  LabelGrid& rooms = plan.rooms;
  std::map<int, Polygon2> polygons;
  for (bool changed = true; changed;) {
    changed = false;
    polygons.clear();
    const std::vector<Polygon2> traced =
        TraceRegions(rooms, plan.ids.empty() ? 0 : *plan.ids.rbegin(), options.polygon_tolerance_m);
    for (const int id : plan.ids) polygons[id] = traced[static_cast<size_t>(id - 1)];
    std::map<int, size_t> total;
    for (const int32_t id : rooms.data)
      if (id) ++total[id];
    for (const int outer : plan.ids) {
      LabelGrid fill(spec, 0);
      RasterizePolygon(polygons[outer], 1, fill);
      // Only the polygon's rows can be filled.
      std::map<int, size_t> inside;
      if (polygons[outer].size() >= 3) {
        const Box2 box = Bounds(polygons[outer]);
        const int y0 = std::max(0, spec.CellY(box.min.y()) - 1),
                  y1 = std::min(spec.height - 1, spec.CellY(box.max.y()) + 1);
        for (size_t c = static_cast<size_t>(y0) * spec.width; c < static_cast<size_t>(y1 + 1) * spec.width; ++c) {
          if (fill.data[c] && rooms.data[c] && rooms.data[c] != outer) ++inside[rooms.data[c]];
        }
      }
      for (const auto& [inner, n] : inside) {
        if (n * 2 < total[inner]) continue;  // a sliver along a shared boundary, not enclosed
        if (SplitAround(plan, outer, fill, options)) {
          ++result.split_around;
          changed = true;
          break;
        }
        for (int32_t& v : rooms.data)
          if (v == inner) v = outer;
        for (const auto& t : plan.types[inner]) {
          auto& list = plan.types[outer];
          if (std::find(list.begin(), list.end(), t) == list.end()) list.push_back(t);
        }
        plan.ids.erase(inner);
        ++result.merged_enclosed;
        changed = true;
        break;
      }
      if (changed) break;
    }
  }
  return polygons;
}

// One open connection per contiguous run of the cell edges `edges`
// (midpoints) between rooms `ra` and `rb`, centred on the run; runs shorter
// than `min_run_m` are left out.
void AddOpenRuns(const std::vector<Vec2>& edges, double cell_m, int ra, int rb, double min_run_m,
                 std::vector<DoorInfo>& doors) {
  for (const std::vector<size_t>& run : ChainedGroups(edges, 1.5 * cell_m)) {
    if (double(run.size()) * cell_m < min_run_m) continue;
    Vec2 centre(0, 0);
    for (const size_t k : run) centre += edges[k];
    DoorInfo open;
    open.floor = 0;
    open.room_a = std::min(ra, rb);
    open.room_b = std::max(ra, rb);
    open.position = centre / double(run.size());
    open.width = double(run.size()) * cell_m;
    open.open = true;
    doors.push_back(open);
  }
}

// One open connection per contiguous run of cell edges that rooms `ra` and
// `rb` share (a ring cut on one line meets twice), centred on the run.
void AddOpenConnections(const LabelGrid& rooms, int ra, int rb, std::vector<DoorInfo>& doors) {
  const GridSpec& spec = rooms.spec;
  std::vector<Vec2> edges;  // midpoints of the cell edges the two pieces share
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (rooms.at(x, y) != ra && rooms.at(x, y) != rb) continue;
      for (const auto& [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
        if (!spec.Contains(nx, ny)) continue;
        const int o = rooms.at(nx, ny);
        if ((rooms.at(x, y) == ra && o == rb) || (rooms.at(x, y) == rb && o == ra)) {
          edges.push_back(0.5 * (spec.CellCenter(x, y) + spec.CellCenter(nx, ny)));
        }
      }
    }
  }
  AddOpenRuns(edges, spec.cell_m, ra, rb, 0, doors);
}

// Open connections where two rooms meet with no wall between them (the
// plan's cells on both sides of the edge are room cells, not wall grown
// into): CubiCasa's open kitchens, living rooms and halls, whose only
// boundary is the change of class. Pairs in `skip` already have theirs.
void AddWallFreeConnections(const LabelGrid& rooms, const Grid<uint8_t>& wall, double min_run_m,
                            const std::set<std::pair<int, int>>& skip, std::vector<DoorInfo>& doors) {
  const GridSpec& spec = rooms.spec;
  std::map<std::pair<int, int>, std::vector<Vec2>> edges;
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const int a = rooms.at(x, y);
      if (a == 0 || wall.at(x, y)) continue;
      for (const auto& [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
        if (!spec.Contains(nx, ny)) continue;
        const int b = rooms.at(nx, ny);
        if (b == 0 || b == a || wall.at(nx, ny)) continue;
        edges[std::minmax(a, b)].push_back(0.5 * (spec.CellCenter(x, y) + spec.CellCenter(nx, ny)));
      }
    }
  }
  for (const auto& [pair, along] : edges) {
    if (!skip.count(pair)) AddOpenRuns(along, spec.cell_m, pair.first, pair.second, min_run_m, doors);
  }
}

}  // namespace

RasterPlanResult LayoutFromRaster(const RasterPlan& plan, const RasterPlanOptions& options) {
  options.Check();
  RasterPlanResult result;
  const GridSpec& spec = plan.spec;
  Require(plan.regions.size() == spec.size() && plan.wall.size() == spec.size(), "import: plan rasters differ in size");
  PlanRooms rooms{plan.regions, plan.types, {}, 0, {}};
  Grid<uint8_t> wall = plan.wall;
  result.dropped_small = DropSmallRegions(rooms.rooms, wall, options.min_room_area_m2);
  SplitWallsBetweenRooms(rooms.rooms, wall, options.wall_growth_m);
  BreakDiagonalPinches(rooms.rooms);
  for (const int32_t id : rooms.rooms.data) {
    if (id) rooms.ids.insert(id);
    rooms.next_id = std::max(rooms.next_id, int(id));
  }
  std::map<int, Polygon2> polygons = ResolveEnclosures(rooms, options, result);
  // The layout: rooms renumbered 1.. in id order, those without an outline left out.
  FloorInfo floor;
  floor.index = 0;
  result.layout.floors.push_back(floor);
  int next = 1;
  std::map<int, int> renumber;
  for (const int id : rooms.ids) {
    if (polygons[id].size() < 3) continue;
    RoomInfo room;
    room.id = next++;
    renumber[id] = room.id;
    room.floor = 0;
    room.polygon = polygons[id];
    MakeCounterClockwise(room.polygon);
    const auto& t = rooms.types[id];
    room.types = t;
    room.type = t.empty() ? "room" : t.front();
    if (room.types.size() < 2) room.types.clear();
    result.layout.rooms.push_back(room);
  }
  for (int32_t& v : rooms.rooms.data) v = v ? (renumber.count(v) ? renumber[v] : 0) : 0;
  // Open connections between the pieces of split rooms, centred on their shared cell edges.
  std::set<std::pair<int, int>> joined;
  for (const auto& [a, b] : rooms.open_pairs) {
    if (renumber.count(a) && renumber.count(b)) {
      AddOpenConnections(rooms.rooms, renumber[a], renumber[b], result.layout.doors);
      joined.insert(std::minmax(renumber[a], renumber[b]));
    }
  }
  if (options.open_boundaries) {
    const size_t before = result.layout.doors.size();
    AddWallFreeConnections(rooms.rooms, wall, options.min_open_boundary_m, joined, result.layout.doors);
    result.open_boundaries = int(result.layout.doors.size() - before);
  }
  result.rooms = std::move(rooms.rooms);
  return result;
}

}  // namespace openplace
