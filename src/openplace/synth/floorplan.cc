#include "openplace/synth/floorplan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "openplace/synth/walls.h"
#include "openplace/util/error.h"

namespace openplace::synth {

void FloorPlanOptions::Check() const {
  Require(floors >= 1 && floors <= 4, "floors must be 1 to 4 (got " + std::to_string(floors) + ")");
  Require(rooms_per_floor >= 4 && rooms_per_floor <= 30,
          "rooms per floor must be 4 to 30 (got " + std::to_string(rooms_per_floor) + ")");
  Require(min_wall_height_m >= 2.2 && max_wall_height_m >= min_wall_height_m && max_wall_height_m <= 5,
          "wall height range must lie in [2.2, 5] m");
  Require(door_min_width_m > 0.5 && door_max_width_m >= door_min_width_m && door_max_width_m <= 1.5,
          "door widths must lie in (0.5, 1.5] m");
  Require(door_height_m > 1.8 && door_height_m < min_wall_height_m, "door height must be below the walls");
  Require(open_plan_probability >= 0 && open_plan_probability <= 1, "open-plan probability must be in [0, 1]");
  Require(l_shape_probability >= 0 && l_shape_probability <= 1, "L-shape probability must be in [0, 1]");
}

namespace {

bool IsSmall(const std::string& type) { return type == "bathroom" || type == "closet" || type == "laundry room"; }

double DrawArea(const std::string& type, Rng& rng) {
  if (type == "bedroom") return rng.Uniform(9, 16);
  if (type == "kitchen") return rng.Uniform(8, 14);
  if (type == "dining room") return rng.Uniform(9, 15);
  if (type == "living room") return rng.Uniform(16, 28);
  if (type == "office") return rng.Uniform(8, 14);
  if (type == "bathroom") return rng.Uniform(3.5, 6.5);
  if (type == "laundry room") return rng.Uniform(3.5, 6);
  return rng.Uniform(1.8, 3.5);  // closet
}

std::vector<std::string> DrawRoomTypes(int count, bool ground_floor, Rng& rng) {
  std::vector<std::string> types;
  if (count >= 5) types.push_back("corridor");
  const bool dwelling = ground_floor || rng.Bernoulli(0.5);
  if (dwelling) types.push_back("kitchen");
  if (ground_floor && static_cast<int>(types.size()) < count) types.push_back("living room");
  if (static_cast<int>(types.size()) < count) types.push_back("bathroom");
  if (dwelling && count >= 7 && rng.Bernoulli(0.7)) types.push_back("dining room");
  static const std::vector<std::pair<std::string, double>> weights = {{"bedroom", 3.0},      {"office", 1.5},
                                                                      {"bathroom", 1.0},     {"closet", 1.0},
                                                                      {"laundry room", 0.5}, {"dining room", 0.2}};
  double total = 0;
  for (const auto& [t, w] : weights) total += w;
  while (static_cast<int>(types.size()) < count) {
    double r = rng.Uniform(0, total);
    for (const auto& [t, w] : weights) {
      if ((r -= w) <= 0) {
        types.push_back(t);
        break;
      }
    }
    if (r > 0) types.push_back("bedroom");
  }
  // Keep at least two big rooms so that both sides of the corridor have one.
  int big = 0;
  for (const std::string& t : types) big += !IsSmall(t) && t != "corridor";
  for (size_t i = 0; big < 2 && i < types.size(); ++i) {
    if (IsSmall(types[i]) && !(types[i] == "bathroom" && std::count(types.begin(), types.end(), "bathroom") == 1)) {
      types[i] = "bedroom";
      ++big;
    }
  }
  return types;
}

// A small room (bathroom, closet, laundry) cut out of a corner of a big
// room's column: at the back (behind the big room) or at the front (on the
// corridor, the big room wrapping behind it), or across the whole back.
struct Attached {
  std::string type;
  double area = 0;
  bool front = false;
  bool full_width = false;  // a strip across the back instead of a corner
  bool at_high_x = false;
};

struct Column {
  std::string type;
  double area = 0;
  std::vector<Attached> attached;  // at most one
  double width = 0;
};

// Replaces the corner vertex (cx, cy) of an axis-aligned polygon by a notch
// of nx by ny, keeping the vertex order.
Polygon2 Notch(const Polygon2& poly, double cx, double cy, double nx, double ny) {
  Polygon2 out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& v = poly[i];
    if (std::abs(v.x() - cx) > 1e-9 || std::abs(v.y() - cy) > 1e-9) {
      out.push_back(v);
      continue;
    }
    const Vec2& prev = poly[(i + n - 1) % n];
    const Vec2& next = poly[(i + 1) % n];
    const Vec2 to_prev = (prev - v).normalized(), to_next = (next - v).normalized();
    const double lp = std::abs(to_prev.x()) > 0.5 ? nx : ny;
    const double ln = std::abs(to_next.x()) > 0.5 ? nx : ny;
    out.push_back(v + to_prev * lp);
    out.push_back(v + to_prev * lp + to_next * ln);
    out.push_back(v + to_next * ln);
  }
  return out;
}

struct FloorGeometry {
  double depth_low = 4.5, depth_high = 4.5, corridor = 1.5;
};

// The floor's columns: one per big room (and per small room that stands
// alone), with small rooms attached to a free corner of a big room's column
// where there is one.
std::vector<Column> MakeColumns(const std::vector<std::string>& types, bool has_corridor,
                                const FloorPlanOptions& options, Rng& rng) {
  std::vector<Column> columns;
  std::vector<std::string> smalls;
  for (size_t i = has_corridor ? 1 : 0; i < types.size(); ++i) {
    if (IsSmall(types[i]))
      smalls.push_back(types[i]);
    else
      columns.push_back({types[i], DrawArea(types[i], rng)});
  }
  for (const std::string& small : smalls) {
    // Attach to a big room with a free front or back corner, else stand alone.
    std::vector<std::pair<size_t, bool>> slots;  // (column, front)
    for (size_t c = 0; c < columns.size(); ++c) {
      if (columns[c].type == "kitchen" || columns[c].type == "dining room") continue;
      if (!columns[c].attached.empty()) continue;
      slots.emplace_back(c, false);
      slots.emplace_back(c, true);
    }
    if (!slots.empty() && rng.Bernoulli(0.85)) {
      const auto [c, front] = slots[rng.Index(slots.size())];
      Attached a;
      a.type = small;
      a.area = DrawArea(small, rng);
      a.front = front;
      a.full_width = !front && !rng.Bernoulli(options.l_shape_probability);
      a.at_high_x = rng.Bernoulli(0.5);
      columns[c].attached.push_back(a);
    } else {
      columns.push_back({small, DrawArea(small, rng)});
    }
  }
  return columns;
}

int FindColumn(const std::vector<Column>& columns, const char* type) {
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i].type == type) return static_cast<int>(i);
  }
  return -1;
}

// Shuffles the columns, keeping an open kitchen-dining pair side by side;
// returns whether the floor has that open pair.
bool OrderColumns(std::vector<Column>& columns, const FloorPlanOptions& options, Rng& rng) {
  for (size_t i = columns.size(); i > 1; --i) std::swap(columns[i - 1], columns[rng.Index(i)]);
  const int k = FindColumn(columns, "kitchen"), d = FindColumn(columns, "dining room");
  if (k < 0 || d < 0 || !rng.Bernoulli(options.open_plan_probability)) return false;
  Column dining = columns[d];
  columns.erase(columns.begin() + d);
  columns.insert(columns.begin() + FindColumn(columns, "kitchen") + 1, dining);
  return true;
}

// Gives each column its width and splits the sequence into the low (y
// small) and high strips at the point that balances their widths (never
// between an open pair); `width` (0: choose it) becomes the footprint's.
// Returns the index of the first column of the high strip.
size_t SplitStrips(std::vector<Column>& columns, const FloorGeometry& geo, bool open_plan, double& width) {
  const double mean_depth = 0.5 * (geo.depth_low + geo.depth_high);
  for (Column& c : columns) {
    double area = c.area;
    for (const Attached& a : c.attached) area += a.area;
    c.width = std::clamp(area / mean_depth, IsSmall(c.type) ? 1.5 : 2.8, 8.0);
  }
  double total = 0;
  for (const Column& c : columns) total += c.width;
  size_t split = 1;
  double acc = columns[0].width;
  while (split + 1 < columns.size() && acc + columns[split].width <= total / 2 + 0.5 * columns[split].width) {
    acc += columns[split].width;
    ++split;
  }
  if (open_plan) {
    // Do not split the open pair across the corridor.
    const int kk = FindColumn(columns, "kitchen");
    if (static_cast<size_t>(kk + 1) == split) split = (split + 1 < columns.size()) ? split + 1 : split - 1;
    if (split == 0) split = 1;
  }
  double low_w = 0, high_w = 0;
  for (size_t i = 0; i < columns.size(); ++i) (i < split ? low_w : high_w) += columns[i].width;
  // The footprint splits the difference: one side stretches, the other shrinks.
  if (width <= 0) width = 0.5 * (low_w + high_w);
  return split;
}

// One strip of columns [begin, end) between y_front (on the corridor) and
// y_back, across the footprint's width: each column's room, its attached
// small room cut out of a corner (or across its back or front). `add_room`
// adds a room and returns its id; the kitchen and dining room ids are kept.
template <typename AddRoom>
void PlaceStrip(const std::vector<Column>& columns, size_t begin, size_t end, double y_front, double y_back,
                double width, AddRoom add_room, int& kitchen_id, int& dining_id, Rng& rng) {
  // Only big rooms stretch to fill the footprint: small rooms stay small.
  double small_w = 0, big_w = 0;
  for (size_t i = begin; i < end; ++i) (IsSmall(columns[i].type) ? small_w : big_w) += columns[i].width;
  const bool stretch_all = big_w <= 0 || width - small_w < 0.5 * big_w;
  const double scale = stretch_all ? width / std::max(small_w + big_w, 1e-9) : (width - small_w) / big_w;
  const double depth = std::abs(y_back - y_front);
  const double dir = y_back > y_front ? 1.0 : -1.0;
  double x = 0;
  for (size_t i = begin; i < end; ++i) {
    const Column& c = columns[i];
    const double w = (stretch_all || !IsSmall(c.type)) ? c.width * scale : c.width;
    const double x0 = x, x1 = (i + 1 == end) ? width : x + w;
    x = x1;
    const double cw = x1 - x0;
    const double ylo = std::min(y_front, y_back), yhi = std::max(y_front, y_back);
    Polygon2 host = RectPolygon(x0, ylo, x1, yhi);
    for (const Attached& a : c.attached) {
      const double bw = std::clamp(std::sqrt(a.area) * rng.Uniform(0.8, 1.2), 1.4, std::max(1.4, cw - 2.0));
      const double bd = std::clamp(a.area / bw, 1.4, depth - 2.2);
      const double y_edge = a.front ? y_front : y_back;
      const double inward = a.front ? dir : -dir;  // from that edge into the column
      if ((!a.full_width || cw > 4.5) && cw >= bw + 2.0) {
        host = Notch(host, a.at_high_x ? x1 : x0, y_edge, bw, bd);
        const double bx0 = a.at_high_x ? x1 - bw : x0;
        add_room(a.type, RectPolygon(bx0, std::min(y_edge, y_edge + inward * bd), bx0 + bw,
                                     std::max(y_edge, y_edge + inward * bd)));
      } else {
        // A strip across the column.
        const double sd = std::clamp(a.area / cw, 1.2, depth - 2.2);
        const double y_cut = y_edge + inward * sd;
        add_room(a.type, RectPolygon(x0, std::min(y_edge, y_cut), x1, std::max(y_edge, y_cut)));
        const double other = a.front ? y_back : y_front;
        host = RectPolygon(x0, std::min(y_cut, other), x1, std::max(y_cut, other));
      }
    }
    const int id = add_room(c.type, host);
    if (c.type == "kitchen") kitchen_id = id;
    if (c.type == "dining room") dining_id = id;
  }
}

// Lays out one floor's rooms; `width` is the footprint width (0: choose it).
void LayOutFloor(BuildingLayout& layout, int floor, const std::vector<std::string>& types,
                 const FloorPlanOptions& options, const FloorGeometry& geo, double& width, int& next_id,
                 std::vector<std::pair<int, int>>& open_pairs, Rng& rng) {
  const bool has_corridor = types.front() == "corridor";
  std::vector<Column> columns = MakeColumns(types, has_corridor, options, rng);
  const bool open_plan = OrderColumns(columns, options, rng);
  const size_t split = SplitStrips(columns, geo, open_plan, width);
  const double y_low_front = geo.depth_low;
  const double y_high_front = geo.depth_low + (has_corridor ? geo.corridor : 0.0);
  const double y_high_back = y_high_front + geo.depth_high;
  auto add_room = [&](const std::string& type, Polygon2 polygon) {
    MakeCounterClockwise(polygon);
    layout.rooms.push_back({next_id++, floor, type, {}, std::move(polygon)});
    return layout.rooms.back().id;
  };
  int kitchen_id = 0, dining_id = 0;
  PlaceStrip(columns, 0, split, y_low_front, 0.0, width, add_room, kitchen_id, dining_id, rng);
  PlaceStrip(columns, split, columns.size(), y_high_front, y_high_back, width, add_room, kitchen_id, dining_id, rng);
  if (has_corridor) add_room("corridor", RectPolygon(0, y_low_front, width, y_high_front));
  if (open_plan && kitchen_id && dining_id) open_pairs.emplace_back(kitchen_id, dining_id);
}

}  // namespace

void AddConnectingDoors(BuildingLayout& layout, const FloorPlanOptions& options, Rng& rng, double min_shared_m) {
  std::set<int> floors;
  for (const RoomInfo& r : layout.rooms) floors.insert(r.floor);
  for (int floor : floors) {
    std::vector<const RoomInfo*> rooms;
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor == floor) rooms.push_back(&r);
    }
    std::set<std::pair<int, int>> linked;  // pairs already joined by a door or an opening
    for (const DoorInfo& d : layout.doors) {
      if (d.floor == floor) linked.insert(std::minmax(d.room_a, d.room_b));
    }
    const RoomInfo* root = rooms.front();
    for (const RoomInfo* r : rooms) {
      if (r->type == "corridor") {
        root = r;
        break;
      }
      if (Area(r->polygon) > Area(root->polygon)) root = r;
    }
    // Grow a tree from the root (Prim's algorithm): existing links first,
    // then the corridor's walls, then the longest shared wall, so that doors
    // open onto the corridor and sit on real walls rather than on stubs.
    std::map<int, bool> reached;
    reached[root->id] = true;
    std::map<std::pair<int, int>, Segment2> shared_wall;
    for (size_t i = 0; i < rooms.size(); ++i) {
      for (size_t j = i + 1; j < rooms.size(); ++j) {
        const auto shared = SharedBoundary(rooms[i]->polygon, rooms[j]->polygon);
        if (!shared.empty()) shared_wall[{rooms[i]->id, rooms[j]->id}] = shared.front();
      }
    }
    for (;;) {
      const RoomInfo *best_from = nullptr, *best_to = nullptr;
      double best_score = -1;
      for (const RoomInfo* from : rooms) {
        if (!reached[from->id]) continue;
        for (const RoomInfo* to : rooms) {
          if (reached[to->id]) continue;
          const auto key = std::minmax(from->id, to->id);
          const bool has_link = linked.count(key) > 0;
          const auto wall = shared_wall.find({key.first, key.second});
          const double len = wall == shared_wall.end() ? 0.0 : wall->second.Length();
          if (!has_link && len < min_shared_m) continue;
          const double score =
              (has_link ? 1000.0 : 0.0) + (from->type == "corridor" ? 100.0 : 0.0) + std::min(len, 4.0);
          if (score > best_score) {
            best_score = score;
            best_from = from;
            best_to = to;
          }
        }
      }
      if (best_to == nullptr) break;
      const auto key = std::minmax(best_from->id, best_to->id);
      if (!linked.count(key)) {
        const Segment2& s = shared_wall.at({key.first, key.second});
        const double len = s.Length();
        double width = rng.Uniform(options.door_min_width_m, options.door_max_width_m);
        if (width > len - 0.5) width = std::max(0.6, len - 0.5);
        const double margin = width / 2 + 0.25;
        const double t = len > 2 * margin ? rng.Uniform(margin, len - margin) : len / 2;
        DoorInfo door;
        door.floor = floor;
        door.room_a = best_from->id;
        door.room_b = best_to->id;
        door.position = s.a + (s.b - s.a) * (t / len);
        door.width = width;
        door.height = options.door_height_m;
        layout.doors.push_back(door);
        linked.insert(key);
      }
      reached[best_to->id] = true;
    }
    for (const RoomInfo* r : rooms) {
      if (!reached[r->id]) {
        throw Error("room " + std::to_string(r->id) + " (" + r->type + ") on floor " + std::to_string(floor) +
                    " shares no wall long enough for a door with a reachable room");
      }
    }
  }
}

void AddWindows(BuildingLayout& layout, Rng& rng) {
  for (const FloorInfo& floor : layout.floors) {
    for (const WallPiece& piece : WallPieces(layout, floor.index)) {
      if (!piece.exterior()) continue;
      const RoomInfo* room = layout.FindRoom(piece.rooms[0]);
      if (room == nullptr || room->type == "corridor" || room->type == "closet") continue;
      const double len = piece.Length();
      if (len < 1.6) continue;
      // No window where a door is.
      bool door_here = false;
      for (const DoorInfo& d : layout.doors) {
        door_here |= d.floor == floor.index && DistanceToSegment(piece.a, piece.b, d.position) < 0.05;
      }
      if (door_here || !rng.Bernoulli(0.8)) continue;
      const bool bathroom = room->type == "bathroom";
      const int count = std::clamp(static_cast<int>(len / 3.2), 1, 3);
      const double width = bathroom ? rng.Uniform(0.5, 0.8) : rng.Uniform(0.8, std::min(1.6, len / count - 0.7));
      for (int i = 0; i < count; ++i) {
        WindowInfo w;
        w.floor = floor.index;
        w.room = room->id;
        w.position = piece.a + (piece.b - piece.a) * ((i + 0.5) / count);
        w.width = width;
        w.sill = bathroom ? 1.4 : rng.Uniform(0.8, 1.0);
        w.top = std::min(2.1, floor.z_ceiling - floor.z_floor - 0.25);
        if (w.top - w.sill > 0.3) layout.windows.push_back(w);
      }
    }
  }
}

BuildingLayout GenerateFloorPlan(const FloorPlanOptions& options, Rng& rng) {
  options.Check();
  for (int attempt = 0; attempt < 25; ++attempt) {
    BuildingLayout layout;
    const double wall_h = rng.Uniform(options.min_wall_height_m, options.max_wall_height_m);
    FloorGeometry geo;
    geo.depth_low = rng.Uniform(3.6, 5.4);
    geo.depth_high = rng.Uniform(3.6, 5.4);
    geo.corridor = rng.Uniform(1.2, 1.8);
    double width = 0;
    int next_id = 1;
    std::vector<std::pair<int, int>> open_pairs;
    for (int f = 0; f < options.floors; ++f) {
      const double z = f * (wall_h + options.slab_thickness_m);
      layout.floors.push_back({f, z, z + wall_h});
      const std::vector<std::string> types = DrawRoomTypes(options.rooms_per_floor, f == 0, rng);
      LayOutFloor(layout, f, types, options, geo, width, next_id, open_pairs, rng);
    }
    for (const auto& [a, b] : open_pairs) {
      const RoomInfo* ra = layout.FindRoom(a);
      const auto shared = SharedBoundary(ra->polygon, layout.FindRoom(b)->polygon);
      if (shared.empty()) continue;
      DoorInfo open;
      open.floor = ra->floor;
      open.room_a = a;
      open.room_b = b;
      open.position = 0.5 * (shared.front().a + shared.front().b);
      open.width = shared.front().Length();
      open.height = layout.floors[ra->floor].z_ceiling - layout.floors[ra->floor].z_floor;
      open.open = true;
      layout.doors.push_back(open);
    }
    try {
      AddConnectingDoors(layout, options, rng);
    } catch (const Error&) {
      continue;  // draw another plan
    }
    // The entrance: an exterior door at one end of the ground-floor corridor.
    for (const RoomInfo& r : layout.rooms) {
      if (r.floor == 0 && r.type == "corridor") {
        const Box2 b = Bounds(r.polygon);
        DoorInfo entrance;
        entrance.room_a = r.id;
        entrance.position = Vec2(b.min.x(), 0.5 * (b.min.y() + b.max.y()));
        entrance.width = std::min(1.0, b.Height() - 0.4);
        entrance.height = options.door_height_m;
        layout.doors.push_back(entrance);
        break;
      }
    }
    AddWindows(layout, rng);
    return layout;
  }
  throw Error("could not generate a connected floor plan; try another seed");
}

}  // namespace openplace::synth
