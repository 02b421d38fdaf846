#pragma once
// The building layout schema shared by synthetic ground truth (truth.json),
// the layouts that `synth --layout` reads, and (later) what segmentation
// writes (rooms.json). Units metres, z up. See docs/FORMATS.md.
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "openplace/geometry/polygon.h"

namespace openplace {

// The raster a segmentation worked on (rooms.json only).
struct FloorGrid {
  double origin_x = 0, origin_y = 0;  // world position of the corner of cell (0, 0), the lowest-y row
  double cell_m = 0.05;
  int width = 0, height = 0;
  std::string label_image;  // 16-bit PNG beside rooms.json, first row = highest y
};

struct FloorInfo {
  int index = 0;
  double z_floor = 0;      // top of the floor slab
  double z_ceiling = 2.7;  // underside of the ceiling
  std::optional<FloorGrid> grid;
};

struct RoomInfo {
  int id = 0;
  int floor = 0;
  std::string type;                // primary type, lower case ("kitchen")
  std::vector<std::string> types;  // all types of an open-plan region (optional)
  Polygon2 polygon;                // counter-clockwise, wall centre lines
  std::optional<double> score;     // detection confidence in [0, 1] (rooms.json only)
  // Underside of this room's ceiling when it is not its floor's: a
  // double-height room standing on `floor` and rising through the storey
  // above (its ceiling that storey's).
  std::optional<double> z_ceiling;
};

struct DoorInfo {
  int floor = 0;
  int room_a = 0, room_b = 0;  // room ids; room_b = 0 for an exterior door
  Vec2 position{0, 0};         // centre of the opening on the wall centre line
  double width = 0.9;
  double height = 2.05;
  bool open = false;  // an open-plan connection (no wall), not a door
};

struct ObjectInfo {
  int id = 0;
  int room = 0;
  std::string category;
  Eigen::Vector3d center{0, 0, 0};  // centre of the oriented box
  Eigen::Vector3d size{0, 0, 0};    // extent along its own x (width), y (depth), z
  double yaw = 0;                   // rotation about z, radians
};

struct WindowInfo {
  int floor = 0;
  int room = 0;
  Vec2 position{0, 0};  // centre on the wall centre line
  double width = 1.2;
  double sill = 0.9;  // height of the bottom above the floor
  double top = 2.1;   // height of the top above the floor
};

struct BuildingLayout {
  std::vector<FloorInfo> floors;
  std::vector<RoomInfo> rooms;
  std::vector<DoorInfo> doors;
  std::vector<WindowInfo> windows;
  std::vector<ObjectInfo> objects;
  bool objects_given = false;                          // a layout file had an "objects" list
  nlohmann::json metadata = nlohmann::json::object();  // free-form provenance

  const RoomInfo* FindRoom(int id) const;
  const FloorInfo* FindFloor(int index) const;
};

nlohmann::json LayoutToJson(const BuildingLayout& layout);

// Moves everything in the layout by `offset` (metres): polygons, floor
// heights and grid origins, doors, windows and objects.
void TranslateLayout(BuildingLayout& layout, const Eigen::Vector3d& offset);
// Throws Error with a message naming the offending entry.
BuildingLayout LayoutFromJson(const nlohmann::json& json);
// File versions: ReadLayout throws FileError naming the file.
BuildingLayout ReadLayout(const std::filesystem::path& path);
void WriteLayout(const std::filesystem::path& path, const BuildingLayout& layout);

}  // namespace openplace
