#pragma once
// Exports of a map directory for robot stacks (`openplace export`,
// docs/FORMATS.md): ROS map_server maps with the rooms as Nav2-ready goals,
// GeoJSON, and SVG plans. Every file goes to a temporary name first.
#include <filesystem>
#include <string>
#include <vector>

#include "openplace/serve/server.h"

namespace openplace {

// Per floor: floor<K>.pgm + floor<K>.yaml (map_server: trinary, resolution,
// origin), floor<K>_rooms.pgm (16-bit room ids on the same grid), and
// rooms.yaml (id, floor, type, polygon, goal pose x, y, yaw in the map
// frame). Throws Error when the map holds no occupancy (built from given
// rooms, or by an openplace before 0.1's occupancy files). Returns the files.
std::vector<std::filesystem::path> ExportRos(const ServedMap& map, const std::filesystem::path& out_dir);
// Per floor floor<K>.geojson: the rooms with their type probabilities and goals.
std::vector<std::filesystem::path> ExportGeoJson(const ServedMap& map, const std::filesystem::path& out_dir);
// Per floor floor<K>.svg: the plan of the map page (rooms coloured by type, labels, goals, doors).
std::vector<std::filesystem::path> ExportSvg(const ServedMap& map, const std::filesystem::path& out_dir);
// The goal pose's yaw: facing the room's centroid from its goal (0 when they coincide).
double GoalYaw(const Vec2& goal, const Vec2& centroid);

}  // namespace openplace
