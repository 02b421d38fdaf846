#include "openplace/serve/export.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "openplace/geometry/polygon.h"
#include "openplace/io/png.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {

namespace {

std::string Name(int floor) { return "floor" + std::to_string(floor); }

void WriteText(const std::filesystem::path& path, const std::string& text,
               std::vector<std::filesystem::path>& written) {
  AtomicFile file(path);
  file.Write(text);
  file.Commit();
  written.push_back(path);
}

// Binary PGM (P5): 8-bit, or 16-bit big-endian when maxval > 255, as map_server and OpenCV read it.
template <typename T>
std::string Pgm(const Image<T>& image, int maxval) {
  std::string out =
      "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n" + std::to_string(maxval) + "\n";
  for (const T v : image.pixels) {
    if (maxval > 255) out += char((v >> 8) & 0xFF);
    out += char(v & 0xFF);
  }
  return out;
}

std::string Number(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << (std::abs(v) < 1e-12 ? 0.0 : v);
  return s.str();
}

const std::map<std::string, std::string>& Palette() {
  static const std::map<std::string, std::string> palette = {
      {"bedroom", "#8ecae6"},     {"bathroom", "#90be6d"}, {"kitchen", "#f9c74f"},  {"dining room", "#f8961e"},
      {"living room", "#f9844a"}, {"office", "#b5838d"},   {"corridor", "#dddddd"}, {"laundry room", "#43aa8b"},
      {"closet", "#a68a64"},      {"other", "#bbbbbb"}};
  return palette;
}

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

}  // namespace

double GoalYaw(const Vec2& goal, const Vec2& centroid) {
  const Vec2 d = centroid - goal;
  return d.norm() < 1e-6 ? 0.0 : std::atan2(d.y(), d.x());
}

std::vector<std::filesystem::path> ExportRos(const ServedMap& served, const std::filesystem::path& out_dir) {
  const BuildingMap& map = served.map;
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(out_dir);
  for (const FloorInfo& floor : map.layout.floors) {
    const auto occupancy = served.dir / (Name(floor.index) + "_occupancy.png");
    if (!floor.grid || !std::filesystem::exists(occupancy)) {
      throw Error("map " + served.dir.string() + " holds no occupancy grid for floor " + std::to_string(floor.index) +
                  " (it was built from given rooms, or by an older openplace): rebuild it from the scan or 2D map "
                  "with openplace build");
    }
    const FloorGrid& grid = *floor.grid;
    const Image8 image = ReadPngGray8(occupancy);
    Require(image.width == grid.width && image.height == grid.height,
            occupancy.string() + ": its size does not match the floor grid of map.json");
    WriteText(out_dir / (Name(floor.index) + ".pgm"), Pgm(image, 255), written);
    std::ostringstream yaml;
    yaml << "image: " << Name(floor.index) << ".pgm\nmode: trinary\nresolution: " << Number(grid.cell_m)
         << "\norigin: [" << Number(grid.origin_x) << ", " << Number(grid.origin_y) << ", 0.0]\nnegate: 0\n"
         << "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
    WriteText(out_dir / (Name(floor.index) + ".yaml"), yaml.str(), written);
    const auto rooms_png = served.dir / (Name(floor.index) + "_rooms.png");
    if (std::filesystem::exists(rooms_png)) {
      WriteText(out_dir / (Name(floor.index) + "_rooms.pgm"), Pgm(ReadPngGray16(rooms_png), 65535), written);
    }
  }
  std::ostringstream rooms;
  rooms << "# openplace rooms: polygons and goal poses in the map frame of floor<K>.yaml (metres, radians)\n"
        << "frame: map\nrooms:\n";
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
    const RoomInfo& info = map.layout.rooms[i];
    const Vec2 goal = map.rooms[i].goal, centroid = Centroid(info.polygon);
    rooms << "  - id: " << info.id << "\n    floor: " << info.floor << "\n    type: \"" << info.type << "\"\n"
          << "    area_m2: " << Number(std::round(Area(info.polygon) * 100) / 100)
          << "\n    goal: {x: " << Number(goal.x()) << ", y: " << Number(goal.y())
          << ", yaw: " << Number(GoalYaw(goal, centroid)) << "}\n    polygon: [";
    for (size_t k = 0; k < info.polygon.size(); ++k) {
      rooms << (k ? ", " : "") << "[" << Number(info.polygon[k].x()) << ", " << Number(info.polygon[k].y()) << "]";
    }
    rooms << "]\n";
  }
  WriteText(out_dir / "rooms.yaml", rooms.str(), written);
  return written;
}

std::vector<std::filesystem::path> ExportGeoJson(const ServedMap& served, const std::filesystem::path& out_dir) {
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(out_dir);
  for (const FloorInfo& floor : served.map.layout.floors) {
    nlohmann::ordered_json fc = RoomsGeoJson(served, floor.index);
    for (auto& feature : fc["features"]) {
      const MapRoom* room = served.map.FindRoom(feature["id"].get<int>());
      nlohmann::ordered_json p = nlohmann::ordered_json::object();
      for (size_t t = 0; room && t < room->type_probabilities.size() && t < served.map.posterior_types.size(); ++t) {
        p[served.map.posterior_types[t]] = room->type_probabilities[t];
      }
      feature["properties"]["type_probabilities"] = p;
    }
    WriteText(out_dir / (Name(floor.index) + ".geojson"), fc.dump(1) + "\n", written);
  }
  return written;
}

std::vector<std::filesystem::path> ExportSvg(const ServedMap& served, const std::filesystem::path& out_dir) {
  const BuildingMap& map = served.map;
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(out_dir);
  for (const FloorInfo& floor : map.layout.floors) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const RoomInfo& room : map.layout.rooms) {
      if (room.floor != floor.index) continue;
      for (const Vec2& p : room.polygon) {
        x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
      }
    }
    if (x0 > x1) continue;                                                          // a floor without rooms
    const double pad = 0.5, w = x1 - x0 + 2 * pad, h = y1 - y0 + 2 * pad, px = 60;  // 60 px per metre
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Number(std::round(w * px)) << "\" height=\""
        << Number(std::round(h * px)) << "\" viewBox=\"" << Number(x0 - pad) << " " << Number(-(y1 + pad)) << " "
        << Number(w) << " " << Number(h) << "\">\n<title>" << XmlEscape(served.name) << " floor " << floor.index
        << "</title>\n<rect x=\"" << Number(x0 - pad) << "\" y=\"" << Number(-(y1 + pad)) << "\" width=\"" << Number(w)
        << "\" height=\"" << Number(h) << "\" fill=\"#fafafa\"/>\n";
    for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
      const RoomInfo& room = map.layout.rooms[i];
      if (room.floor != floor.index) continue;
      const auto colour = Palette().find(room.type);
      svg << "<polygon points=\"";
      for (size_t k = 0; k < room.polygon.size(); ++k) {
        svg << (k ? " " : "") << Number(room.polygon[k].x()) << "," << Number(-room.polygon[k].y());
      }
      svg << "\" fill=\"" << (colour != Palette().end() ? colour->second : "#eeeeee")
          << "\" fill-opacity=\"0.6\" stroke=\"#555\" stroke-width=\"0.04\"><title>room " << room.id << ": "
          << XmlEscape(room.type.empty() ? "unknown" : room.type) << "</title></polygon>\n";
    }
    for (const DoorInfo& d : map.layout.doors) {
      if (d.floor != floor.index) continue;
      svg << "<circle cx=\"" << Number(d.position.x()) << "\" cy=\"" << Number(-d.position.y()) << "\" r=\""
          << Number(std::max(0.1, d.width / 2)) << "\" fill=\"none\" stroke=\"#06c\" stroke-width=\"0.12\"/>\n";
    }
    // Goals first, labels over them, each as large as fits its room's box
    // (0.42 m at most), as on the map page.
    for (size_t i = 0; i < map.layout.rooms.size(); ++i) {
      if (map.layout.rooms[i].floor != floor.index) continue;
      const Vec2 g = map.rooms[i].goal;
      svg << "<circle cx=\"" << Number(g.x()) << "\" cy=\"" << Number(-g.y()) << "\" r=\"0.12\" fill=\"#d00\"/>\n";
    }
    for (const RoomInfo& room : map.layout.rooms) {
      if (room.floor != floor.index) continue;
      const Vec2 c = Centroid(room.polygon);
      const Box2 box = Bounds(room.polygon);
      const std::string name = std::to_string(room.id) + " " + room.type;
      const double size = std::clamp(
          std::min(0.9 * (box.max.x() - box.min.x()) / (0.6 * double(name.size())), 0.8 * (box.max.y() - box.min.y())),
          0.1, 0.42);
      svg << "<text x=\"" << Number(c.x()) << "\" y=\"" << Number(-c.y()) << "\" font-size=\"" << Number(size)
          << "\" text-anchor=\"middle\" font-family=\"sans-serif\">" << XmlEscape(name) << "</text>\n";
    }
    svg << "</svg>\n";
    WriteText(out_dir / (Name(floor.index) + ".svg"), svg.str(), written);
  }
  return written;
}

}  // namespace openplace
