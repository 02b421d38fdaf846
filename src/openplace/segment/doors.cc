#include "openplace/segment/doors.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "openplace/geometry/polygon.h"
#include "openplace/segment/components.h"
#include "openplace/util/error.h"

namespace openplace {

void DoorDetectionOptions::Check() const {
  Require(search_m > 0 && search_m <= 2, "doors: the search distance must be in (0, 2] m");
  Require(min_width_m > 0 && max_width_m > min_width_m, "doors: the width limits must satisfy 0 < min < max");
  Require(min_side_cells >= 1, "doors: a side needs at least one cell");
  Require(merge_m >= 0, "doors: the merge distance must not be negative");
  Require(max_thickness_m > 0, "doors: the largest lintel thickness must be positive");
  Require(clear_m > 0, "doors: the clear depth must be positive");
  Require(min_floor_under_outside >= 0 && min_floor_under_outside <= 1,
          "doors: the share of floor under a door to the outside must be in [0, 1]");
  Require(open_gap_m >= 0 && open_gap_m <= 2, "doors: the open-connection gap must be in [0, 2] m");
  Require(open_clear_m >= 0 && open_min_width_m > 0, "doors: open connections need a clearance >= 0 and a width > 0");
  Require(open_min_floor_seen >= 0 && open_min_floor_seen <= 1,
          "doors: the share of floor seen along an open connection must be in [0, 1]");
}

namespace {

struct Lintel {
  std::vector<std::array<int, 2>> cells;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};

std::vector<Lintel> Lintels(const Grid<uint8_t>& lintel) {
  int count = 0;
  const LabelGrid labels = LabelComponents(
      lintel.spec, Connectivity::kEight, [&](int x, int y) { return lintel.at(x, y) != 0; }, &count);
  std::vector<Lintel> out(static_cast<size_t>(count));
  for (int y = 0; y < labels.height(); ++y) {
    for (int x = 0; x < labels.width(); ++x) {
      const int id = labels.at(x, y);
      if (id == 0) continue;
      Lintel& l = out[size_t(id - 1)];
      l.cells.push_back({x, y});
      l.x0 = std::min(l.x0, x), l.y0 = std::min(l.y0, y), l.x1 = std::max(l.x1, x), l.y1 = std::max(l.y1, y);
    }
  }
  return out;
}

// What lies within `radius` cells (Chebyshev) of the lintel: cells per room
// id, and under key 0 the cells outside the footprint.
std::map<int, int> Beside(const Lintel& l, const LabelGrid& rooms, const Grid<uint8_t>& footprint, int radius) {
  const GridSpec& spec = rooms.spec;
  Grid<uint8_t> near(GridSpec{0, 0, 1, l.x1 - l.x0 + 1 + 2 * radius, l.y1 - l.y0 + 1 + 2 * radius}, 0);
  for (const auto& [x, y] : l.cells) {
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx) near.at(x - l.x0 + radius + dx, y - l.y0 + radius + dy) = 1;
  }
  std::map<int, int> seen;
  for (int v = 0; v < near.height(); ++v) {
    for (int u = 0; u < near.width(); ++u) {
      if (!near.at(u, v)) continue;
      const int x = l.x0 - radius + u, y = l.y0 - radius + v;
      if (!spec.Contains(x, y)) {
        ++seen[0];
        continue;
      }
      if (rooms.at(x, y) > 0)
        ++seen[rooms.at(x, y)];
      else if (!footprint.at(x, y))
        ++seen[0];
    }
  }
  return seen;
}

// A door is open at body height on both sides of its lintel: walk from the
// lintel's centre line (and a quarter of its width to either side) along its
// normal for `depth` cells each way. A wall face whose lower part tall
// furniture hides looks like a lintel too, but the furniture's front stands
// right beside it.
bool OpenOnBothSides(const Lintel& l, const Grid<uint8_t>& wall, int depth) {
  const bool along_x = (l.x1 - l.x0) >= (l.y1 - l.y0);
  const int blocked_needed = 2;  // of three probe lines
  for (const int side : {-1, 1}) {
    int blocked = 0;
    for (const double t : {0.25, 0.5, 0.75}) {
      const int u = along_x ? int(std::lround(l.x0 + t * (l.x1 - l.x0))) : int(std::lround(l.y0 + t * (l.y1 - l.y0)));
      const int start = side > 0 ? (along_x ? l.y1 : l.x1) : (along_x ? l.y0 : l.x0);
      for (int k = 1; k <= depth; ++k) {
        const int v = start + side * k;
        const int x = along_x ? u : v, y = along_x ? v : u;
        if (!wall.spec.Contains(x, y)) break;
        if (wall.at(x, y)) {
          ++blocked;
          break;
        }
      }
    }
    if (blocked >= blocked_needed) return false;
  }
  return true;
}

// Share of the lintel's cells with floor seen at or next to them.
double FloorUnder(const Lintel& l, const Grid<uint8_t>& floor_seen) {
  int with_floor = 0;
  for (const auto& [x, y] : l.cells) {
    bool seen = false;
    for (int dy = -1; dy <= 1 && !seen; ++dy)
      for (int dx = -1; dx <= 1 && !seen; ++dx)
        seen = floor_seen.spec.Contains(x + dx, y + dy) && floor_seen.at(x + dx, y + dy);
    with_floor += seen;
  }
  return double(with_floor) / double(l.cells.size());
}

}  // namespace

std::vector<DoorInfo> DetectDoors(const Grid<uint8_t>& lintel, const Grid<uint8_t>& wall, const LabelGrid& rooms,
                                  const Grid<uint8_t>& footprint, const Grid<uint8_t>& floor_seen, int floor,
                                  const DoorDetectionOptions& options) {
  options.Check();
  std::vector<DoorInfo> doors;
  if (lintel.size() == 0) return doors;
  Require(lintel.width() == rooms.width() && lintel.height() == rooms.height() && footprint.width() == rooms.width() &&
              footprint.height() == rooms.height() && wall.width() == rooms.width() && wall.height() == rooms.height(),
          "doors: the lintel, wall, room and footprint grids differ in size");
  Require(floor_seen.size() == 0 || (floor_seen.width() == rooms.width() && floor_seen.height() == rooms.height()),
          "doors: the floor grid differs in size from the rooms'");
  const double cell = rooms.spec.cell_m;
  const int radius = std::max(1, int(std::lround(options.search_m / cell)));
  const int depth = std::max(1, int(std::lround(options.clear_m / cell)));
  for (const Lintel& l : Lintels(lintel)) {
    const double extent = (std::max(l.x1 - l.x0, l.y1 - l.y0) + 1) * cell;
    const double thickness = (std::min(l.x1 - l.x0, l.y1 - l.y0) + 1) * cell;
    if (extent < options.min_width_m || extent > options.max_width_m || thickness > options.max_thickness_m) continue;
    if (!OpenOnBothSides(l, wall, depth)) continue;
    const std::map<int, int> seen = Beside(l, rooms, footprint, radius);
    std::vector<std::pair<int, int>> sides;  // (cells, room id), rooms only
    for (const auto& [id, n] : seen)
      if (id > 0 && n >= options.min_side_cells) sides.emplace_back(n, id);
    std::sort(sides.rbegin(), sides.rend());
    const auto outside = seen.find(0);
    const bool to_outside = outside != seen.end() && outside->second >= options.min_side_cells;
    if (sides.empty() || (sides.size() == 1 && !to_outside)) continue;
    if (sides.size() == 1 && floor_seen.size() > 0 && FloorUnder(l, floor_seen) < options.min_floor_under_outside)
      continue;
    DoorInfo door;
    door.floor = floor;
    door.room_a = sides[0].second;
    door.room_b = sides.size() >= 2 ? sides[1].second : 0;
    Vec2 centre(0, 0);
    for (const auto& [x, y] : l.cells) centre += rooms.spec.CellCenter(x, y);
    door.position = centre / double(l.cells.size());
    door.width = extent;
    // The two faces of a wall each carry a lintel line (the wall's core is
    // not seen): one door.
    const auto same = std::find_if(doors.begin(), doors.end(), [&](const DoorInfo& d) {
      return std::minmax(d.room_a, d.room_b) == std::minmax(door.room_a, door.room_b) &&
             (d.position - door.position).norm() < options.merge_m;
    });
    if (same == doors.end()) {
      doors.push_back(door);
    } else {
      same->position = 0.5 * (same->position + door.position);
      same->width = std::max(same->width, door.width);
    }
  }
  return doors;
}

std::vector<DoorInfo> DetectOpenConnections(const Grid<uint8_t>& wall, const Grid<uint8_t>& lintel,
                                            const LabelGrid& rooms, const Grid<uint8_t>& floor_seen, int floor,
                                            const DoorDetectionOptions& options) {
  options.Check();
  std::vector<DoorInfo> out;
  if (wall.size() == 0) return out;
  Require(
      wall.width() == rooms.width() && wall.height() == rooms.height() &&
          (lintel.size() == 0 || (lintel.width() == rooms.width() && lintel.height() == rooms.height())) &&
          (floor_seen.size() == 0 || (floor_seen.width() == rooms.width() && floor_seen.height() == rooms.height())),
      "doors: the wall, lintel, floor and room grids differ in size");
  const GridSpec& spec = rooms.spec;
  const double cell = spec.cell_m;
  const int gap = int(std::lround(options.open_gap_m / cell));
  const int clear = int(std::lround(options.open_clear_m / cell));
  const auto blocked = [&](int x, int y) {
    return spec.Contains(x, y) && (wall.at(x, y) || (lintel.size() > 0 && lintel.at(x, y)));
  };
  const auto floor_near = [&](int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (spec.Contains(x + dx, y + dy) && floor_seen.at(x + dx, y + dy)) return true;
    return false;
  };
  // Per pair of rooms, the midpoints of the lines joining them and whether
  // floor was seen along each.
  struct Edges {
    std::vector<Vec2> mid;
    std::vector<uint8_t> floor;
  };
  std::map<std::pair<int, int>, Edges> edges;
  // From each room cell, right and up: the first other room within the gap,
  // across cells of no room; the stretch from `clear` cells before to
  // `clear` after, one cell to either side, must hold no structure.
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const int a = rooms.at(x, y);
      if (a <= 0) continue;
      for (const auto& [ux, uy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        int k = 1, b = 0;
        for (; k <= gap + 1; ++k) {
          const int qx = x + k * ux, qy = y + k * uy;
          if (!spec.Contains(qx, qy)) break;
          b = rooms.at(qx, qy);
          if (b != 0) break;
        }
        if (b <= 0 || b == a) continue;
        bool free = true;
        for (int t = -clear; t <= k + clear && free; ++t)
          for (int s = -1; s <= 1 && free; ++s) free = !blocked(x + t * ux + s * uy, y + t * uy + s * ux);
        if (!free) continue;
        bool floor_seen_here = floor_seen.size() == 0;
        for (int t = 0; t <= k && !floor_seen_here; ++t) floor_seen_here = floor_near(x + t * ux, y + t * uy);
        const Vec2 mid = 0.5 * (spec.CellCenter(x, y) + spec.CellCenter(x + k * ux, y + k * uy));
        Edges& e = edges[std::minmax(a, b)];
        e.mid.push_back(mid);
        e.floor.push_back(floor_seen_here);
      }
    }
  }
  // Runs: edges of a pair within two cells of each other.
  for (const auto& [pair, along] : edges) {
    for (const std::vector<size_t>& run : ChainedGroups(along.mid, 2.0 * cell)) {
      const double width = double(run.size()) * cell;
      size_t with_floor = 0;
      Vec2 centre(0, 0);
      for (const size_t i : run) centre += along.mid[i], with_floor += along.floor[i];
      if (width < options.open_min_width_m || double(with_floor) < options.open_min_floor_seen * double(run.size()))
        continue;
      DoorInfo open;
      open.floor = floor;
      open.room_a = pair.first;
      open.room_b = pair.second;
      open.position = centre / double(run.size());
      open.width = width;
      open.open = true;
      out.push_back(open);
    }
  }
  return out;
}

}  // namespace openplace
