#include "openplace/io/layout.h"

#include <cmath>

#include "openplace/io/json_number.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
using json = nlohmann::json;

// Metric values are written with millimetre precision; the files stay short
// and diff well, and the generator works at that precision anyway.
double Mm(double v) { return std::round(v * 1000.0) / 1000.0; }
json Point2(const Vec2& p) { return json::array({Mm(p.x()), Mm(p.y())}); }
json Point3(const Eigen::Vector3d& p) { return json::array({Mm(p.x()), Mm(p.y()), Mm(p.z())}); }

const json& Field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw Error(where + ": missing \"" + key + "\"");
  return j.at(key);
}
double Number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Error(where + ": expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw Error(where + ": not a finite number");
  return v;
}
int Integer(const json& j, const std::string& where) {
  if (!j.is_number_integer()) throw Error(where + ": expected an integer");
  return JsonInteger<int>(j);
}
// Coordinates beyond this many metres are no building on Earth (survey
// grids reach 10^7 m); past it areas overflow to infinity.
constexpr double kMaxCoordinateM = 1e8;
Vec2 ParsePoint2(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2) throw Error(where + ": expected [x, y]");
  const Vec2 p(Number(j[0], where), Number(j[1], where));
  if (std::abs(p.x()) > kMaxCoordinateM || std::abs(p.y()) > kMaxCoordinateM) {
    throw Error(where + ": a coordinate beyond 10^8 m");
  }
  return p;
}
Eigen::Vector3d ParsePoint3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": expected [x, y, z]");
  return Eigen::Vector3d(Number(j[0], where), Number(j[1], where), Number(j[2], where));
}
double NumberOr(const json& j, const char* key, double fallback, const std::string& where) {
  return j.contains(key) ? Number(j.at(key), where + "." + key) : fallback;
}
}  // namespace

const RoomInfo* BuildingLayout::FindRoom(int id) const {
  for (const RoomInfo& r : rooms) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

const FloorInfo* BuildingLayout::FindFloor(int index) const {
  for (const FloorInfo& f : floors) {
    if (f.index == index) return &f;
  }
  return nullptr;
}

void TranslateLayout(BuildingLayout& layout, const Eigen::Vector3d& offset) {
  if (offset.isZero()) return;
  const Vec2 xy(offset.x(), offset.y());
  for (FloorInfo& f : layout.floors) {
    f.z_floor += offset.z();
    f.z_ceiling += offset.z();
    if (f.grid) {
      f.grid->origin_x += offset.x();
      f.grid->origin_y += offset.y();
    }
  }
  for (RoomInfo& r : layout.rooms) {
    for (Vec2& v : r.polygon) v += xy;
    if (r.z_ceiling) *r.z_ceiling += offset.z();
  }
  for (DoorInfo& d : layout.doors) d.position += xy;
  for (WindowInfo& w : layout.windows) w.position += xy;
  for (ObjectInfo& o : layout.objects) o.center += offset;
}

json LayoutToJson(const BuildingLayout& layout) {
  json out = json::object();
  out["units"] = "m";
  out["up"] = "z";
  if (!layout.metadata.empty()) out["metadata"] = layout.metadata;
  json floors = json::array();
  for (const FloorInfo& f : layout.floors) {
    json floor = {{"index", f.index}, {"z_floor", Mm(f.z_floor)}, {"z_ceiling", Mm(f.z_ceiling)}};
    if (f.grid) {
      floor["grid"] = {{"origin", json::array({f.grid->origin_x, f.grid->origin_y})},
                       {"cell_size", f.grid->cell_m},
                       {"width", f.grid->width},
                       {"height", f.grid->height}};
      floor["label_image"] = f.grid->label_image;
    }
    floors.push_back(floor);
  }
  out["floors"] = floors;
  json rooms = json::array();
  for (const RoomInfo& r : layout.rooms) {
    json room = {{"id", r.id}, {"floor", r.floor}, {"type", r.type}};
    if (!r.types.empty()) room["types"] = r.types;
    json polygon = json::array();
    for (const Vec2& p : r.polygon) polygon.push_back(Point2(p));
    room["polygon"] = polygon;
    if (r.z_ceiling) room["z_ceiling"] = Mm(*r.z_ceiling);
    if (r.score) {
      room["area_m2"] = Mm(Area(r.polygon));
      room["centroid"] = Point2(Centroid(r.polygon));
      room["score"] = std::round(*r.score * 1e4) / 1e4;
    }
    rooms.push_back(room);
  }
  out["rooms"] = rooms;
  json doors = json::array();
  for (const DoorInfo& d : layout.doors) {
    doors.push_back({{"floor", d.floor},
                     {"rooms", json::array({d.room_a, d.room_b})},
                     {"position", Point2(d.position)},
                     {"width", Mm(d.width)},
                     {"height", Mm(d.height)},
                     {"kind", d.open ? "open" : "door"}});
  }
  out["doors"] = doors;
  json windows = json::array();
  for (const WindowInfo& w : layout.windows) {
    windows.push_back({{"floor", w.floor},
                       {"room", w.room},
                       {"position", Point2(w.position)},
                       {"width", Mm(w.width)},
                       {"sill", Mm(w.sill)},
                       {"top", Mm(w.top)}});
  }
  out["windows"] = windows;
  json objects = json::array();
  for (const ObjectInfo& o : layout.objects) {
    objects.push_back(
        {{"id", o.id},
         {"room", o.room},
         {"category", o.category},
         {"box", {{"center", Point3(o.center)}, {"size", Point3(o.size)}, {"yaw", std::round(o.yaw * 1e6) / 1e6}}}});
  }
  out["objects"] = objects;
  return out;
}

namespace {

FloorInfo FloorFromJson(const json& fj, const std::string& w) {
  FloorInfo f;
  f.index = Integer(Field(fj, "index", w), w + ".index");
  f.z_floor = Number(Field(fj, "z_floor", w), w + ".z_floor");
  f.z_ceiling = Number(Field(fj, "z_ceiling", w), w + ".z_ceiling");
  if (f.z_ceiling <= f.z_floor) throw Error(w + ": z_ceiling must be above z_floor");
  if (!fj.contains("grid")) return f;
  const json& g = fj.at("grid");
  FloorGrid grid;
  const Vec2 origin = ParsePoint2(Field(g, "origin", w + ".grid"), w + ".grid.origin");
  grid.origin_x = origin.x();
  grid.origin_y = origin.y();
  grid.cell_m = Number(Field(g, "cell_size", w + ".grid"), w + ".grid.cell_size");
  grid.width = Integer(Field(g, "width", w + ".grid"), w + ".grid.width");
  grid.height = Integer(Field(g, "height", w + ".grid"), w + ".grid.height");
  if (grid.cell_m <= 0 || grid.width <= 0 || grid.height <= 0 || int64_t(grid.width) * grid.height > 400'000'000) {
    throw Error(w + ".grid: invalid size");
  }
  if (fj.contains("label_image") && fj.at("label_image").is_string()) {
    grid.label_image = fj.at("label_image").get<std::string>();
  }
  f.grid = grid;
  return f;
}

RoomInfo RoomFromJson(const json& rj, const std::string& w) {
  RoomInfo r;
  r.id = Integer(Field(rj, "id", w), w + ".id");
  if (r.id <= 0) throw Error(w + ": room ids must be positive");
  r.floor = rj.contains("floor") ? Integer(rj.at("floor"), w + ".floor") : 0;
  if (rj.contains("type")) {
    if (!rj.at("type").is_string()) throw Error(w + ".type: expected a string");
    r.type = rj.at("type").get<std::string>();
  }
  if (rj.contains("types")) {
    const json& types = rj.at("types");
    if (!types.is_array()) throw Error(w + ".types: expected a list of strings");
    for (const json& t : types) {
      if (!t.is_string()) throw Error(w + ".types: expected a list of strings");
      r.types.push_back(t.get<std::string>());
    }
    if (r.type.empty() && !r.types.empty()) r.type = r.types.front();
  }
  const json& poly = Field(rj, "polygon", w);
  if (!poly.is_array() || poly.size() < 3) throw Error(w + ".polygon: expected at least 3 [x, y] points");
  for (size_t k = 0; k < poly.size(); ++k)
    r.polygon.push_back(ParsePoint2(poly[k], w + ".polygon[" + std::to_string(k) + "]"));
  if (Area(r.polygon) <= 0) throw Error(w + ".polygon: zero area");
  MakeCounterClockwise(r.polygon);
  if (rj.contains("score")) r.score = Number(rj.at("score"), w + ".score");
  if (rj.contains("z_ceiling")) r.z_ceiling = Number(rj.at("z_ceiling"), w + ".z_ceiling");
  return r;
}

// A door between rooms already read (room 0: the outside).
DoorInfo DoorFromJson(const json& dj, const std::string& w, const BuildingLayout& layout) {
  DoorInfo d;
  const json& pair = Field(dj, "rooms", w);
  if (!pair.is_array() || pair.size() != 2) throw Error(w + ".rooms: expected [room, room]");
  d.room_a = Integer(pair[0], w + ".rooms");
  d.room_b = Integer(pair[1], w + ".rooms");
  const RoomInfo* a = layout.FindRoom(d.room_a);
  if (a == nullptr) throw Error(w + ": unknown room " + std::to_string(d.room_a));
  if (d.room_b != 0 && layout.FindRoom(d.room_b) == nullptr)
    throw Error(w + ": unknown room " + std::to_string(d.room_b));
  d.floor = dj.contains("floor") ? Integer(dj.at("floor"), w + ".floor") : a->floor;
  d.position = ParsePoint2(Field(dj, "position", w), w + ".position");
  d.width = NumberOr(dj, "width", 0.9, w);
  d.height = NumberOr(dj, "height", 2.05, w);
  if (d.width <= 0 || d.height <= 0) throw Error(w + ": width and height must be positive");
  d.open = dj.contains("kind") && dj.at("kind") == "open";
  return d;
}

WindowInfo WindowFromJson(const json& wj, const std::string& w) {
  WindowInfo win;
  win.room = wj.contains("room") ? Integer(wj.at("room"), w + ".room") : 0;
  win.floor = wj.contains("floor") ? Integer(wj.at("floor"), w + ".floor") : 0;
  win.position = ParsePoint2(Field(wj, "position", w), w + ".position");
  win.width = NumberOr(wj, "width", 1.2, w);
  win.sill = NumberOr(wj, "sill", 0.9, w);
  win.top = NumberOr(wj, "top", 2.1, w);
  if (win.width <= 0 || win.top <= win.sill) throw Error(w + ": invalid window size");
  return win;
}

ObjectInfo ObjectFromJson(const json& oj, const std::string& w, size_t index) {
  ObjectInfo o;
  o.id = oj.contains("id") ? Integer(oj.at("id"), w + ".id") : static_cast<int>(index + 1);
  o.room = oj.contains("room") ? Integer(oj.at("room"), w + ".room") : 0;
  const json& cat = Field(oj, "category", w);
  if (!cat.is_string()) throw Error(w + ".category: expected a string");
  o.category = cat.get<std::string>();
  const json& box = Field(oj, "box", w);
  o.center = ParsePoint3(Field(box, "center", w + ".box"), w + ".box.center");
  o.size = ParsePoint3(Field(box, "size", w + ".box"), w + ".box.size");
  o.yaw = NumberOr(box, "yaw", 0.0, w + ".box");
  if ((o.size.array() <= 0).any()) throw Error(w + ".box.size: must be positive");
  return o;
}

// Calls read(element, "key[i]", i) for every element of the list j[key]
// (absent: nothing; not a list: an error naming the key).
template <typename Read>
void ForEachListed(const json& j, const char* key, bool required, Read read) {
  if (!j.contains(key)) {
    if (required) Field(j, key, "layout");  // throws, naming the missing key
    return;
  }
  const json& list = j.at(key);
  if (!list.is_array()) throw Error(std::string("layout: \"") + key + "\" must be a list");
  for (size_t i = 0; i < list.size(); ++i) read(list[i], std::string(key) + "[" + std::to_string(i) + "]", i);
}

}  // namespace

BuildingLayout LayoutFromJson(const json& j) {
  if (!j.is_object()) throw Error("layout: expected a JSON object");
  if (j.contains("units") && j.at("units") != "m") throw Error("layout: units must be \"m\"");
  BuildingLayout layout;
  if (j.contains("metadata")) layout.metadata = j.at("metadata");
  ForEachListed(j, "floors", false,
                [&](const json& e, const std::string& w, size_t) { layout.floors.push_back(FloorFromJson(e, w)); });
  ForEachListed(j, "rooms", true, [&](const json& e, const std::string& w, size_t) {
    RoomInfo r = RoomFromJson(e, w);
    if (layout.FindRoom(r.id) != nullptr) throw Error(w + ": duplicate room id " + std::to_string(r.id));
    const FloorInfo* floor = layout.FindFloor(r.floor);
    if (r.z_ceiling && floor != nullptr && *r.z_ceiling <= floor->z_ceiling) {
      throw Error(w + ".z_ceiling: a room's own ceiling must be above its floor's (" +
                  std::to_string(floor->z_ceiling) + " m)");
    }
    layout.rooms.push_back(std::move(r));
  });
  ForEachListed(j, "doors", false, [&](const json& e, const std::string& w, size_t) {
    layout.doors.push_back(DoorFromJson(e, w, layout));
  });
  ForEachListed(j, "windows", false,
                [&](const json& e, const std::string& w, size_t) { layout.windows.push_back(WindowFromJson(e, w)); });
  if (j.contains("objects")) layout.objects_given = true;
  ForEachListed(j, "objects", false, [&](const json& e, const std::string& w, size_t i) {
    layout.objects.push_back(ObjectFromJson(e, w, i));
  });
  return layout;
}

BuildingLayout ReadLayout(const std::filesystem::path& path) {
  const std::string text = ReadFileToString(path, 256 << 20);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw FileError(path.string(), std::string("invalid JSON: ") + e.what());
  }
  try {
    return LayoutFromJson(j);
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw FileError(path.string(), e.what());
  }
}

void WriteLayout(const std::filesystem::path& path, const BuildingLayout& layout) {
  WriteFileAtomically(path, LayoutToJson(layout).dump(1) + "\n");
}

}  // namespace openplace
