#pragma once
// 2D occupancy maps: a ROS map_server pair (map.yaml + its image) or a bare
// PNG/PGM with a given resolution. Pixels are classified as map_server does
// in trinary mode: p = (255 - v) / 255 (v / 255 when negate is set);
// occupied when p > occupied_thresh, free when p < free_thresh, else unknown.
#include <filesystem>
#include <optional>

#include "openplace/io/png.h"

namespace openplace {

struct OccupancyMap {
  Image8 image;  // grey values as stored, row 0 at the top
  double resolution_m = 0.05;
  double origin_x = 0, origin_y = 0, origin_yaw = 0;  // world pose of the lower-left pixel's corner
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::filesystem::path image_path;

  enum class Cell : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };
  Cell Classify(uint8_t v) const;
};

// `path` is a .yaml (map_server) or an image (.png, .pgm); an image needs
// `resolution_m`. Throws FileError naming the file and the problem.
OccupancyMap ReadOccupancyMap(const std::filesystem::path& path, std::optional<double> resolution_m = std::nullopt);

// Netpbm grey images: P5 (8 or 16 bit, 16 reduced to 8) and P2.
Image8 ReadPgm(const std::filesystem::path& path, uint64_t max_pixels = 400'000'000);

}  // namespace openplace
