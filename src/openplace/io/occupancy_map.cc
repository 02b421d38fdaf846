#include "openplace/io/occupancy_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "openplace/io/scalar.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace fs = std::filesystem;

OccupancyMap::Cell OccupancyMap::Classify(uint8_t v) const {
  const double p = negate ? v / 255.0 : (255.0 - v) / 255.0;
  if (p > occupied_thresh) return Cell::kOccupied;
  if (p < free_thresh) return Cell::kFree;
  return Cell::kUnknown;
}

Image8 ReadPgm(const fs::path& path, uint64_t max_pixels) {
  const std::string data = ReadFileToString(path, size_t{2} << 30);
  size_t pos = 0;
  auto token = [&]() -> std::string {
    for (;;) {
      while (pos < data.size() && std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
      if (pos < data.size() && data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    const size_t start = pos;
    while (pos < data.size() && !std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
    return data.substr(start, pos - start);
  };
  const std::string magic = token();
  if (magic != "P5" && magic != "P2") throw FileError(path.string(), "not a PGM file (expected P5 or P2)");
  auto number = [&](const char* what) {
    const auto v = io_internal::ParseNumber(token());
    if (!v || *v < 1 || *v != std::floor(*v) || *v > 1e6)
      throw FileError(path.string(), std::string("invalid PGM ") + what);
    return static_cast<int64_t>(*v);
  };
  const int64_t w = number("width"), h = number("height"), maxval = number("maximum value");
  if (maxval > 65535) throw FileError(path.string(), "invalid PGM maximum value");
  if (static_cast<uint64_t>(w) * static_cast<uint64_t>(h) > max_pixels)
    throw FileError(path.string(), "image larger than the limit");
  Image8 image(static_cast<int>(w), static_cast<int>(h), 1);
  const size_t n = image.pixels.size();
  if (magic == "P5") {
    ++pos;  // the single whitespace after maxval
    const size_t bytes = maxval > 255 ? 2 : 1;
    if (data.size() < pos + n * bytes) throw FileError(path.string(), "truncated PGM data");
    for (size_t i = 0; i < n; ++i) {
      const unsigned v = bytes == 2 ? (static_cast<unsigned char>(data[pos + 2 * i]) << 8) |
                                          static_cast<unsigned char>(data[pos + 2 * i + 1])
                                    : static_cast<unsigned char>(data[pos + i]);
      image.pixels[i] = static_cast<uint8_t>(std::lround(255.0 * v / maxval));
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      const auto v = io_internal::ParseNumber(token());
      if (!v || *v < 0 || *v > maxval) throw FileError(path.string(), "truncated or invalid PGM data");
      image.pixels[i] = static_cast<uint8_t>(std::lround(255.0 * *v / maxval));
    }
  }
  return image;
}

namespace {

Image8 ReadGreyImage(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".pgm" || ext == ".pnm") return ReadPgm(path);
  return ReadPngGray8(path);
}

std::string Trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) s = s.substr(1, s.size() - 2);
  return s;
}

}  // namespace

OccupancyMap ReadOccupancyMap(const fs::path& path, std::optional<double> resolution_m) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  OccupancyMap map;
  if (ext == ".yaml" || ext == ".yml") {
    // map_server's YAML is flat "key: value" lines; origin is [x, y, yaw].
    const std::string text = ReadFileToString(path, 1 << 20);
    std::istringstream in(text);
    std::string line, image;
    std::optional<double> resolution;
    while (std::getline(in, line)) {
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line = line.substr(0, hash);
      const size_t colon = line.find(':');
      if (colon == std::string::npos) continue;
      const std::string key = Trim(line.substr(0, colon)), value = Trim(line.substr(colon + 1));
      auto number = [&]() {
        const auto v = io_internal::ParseNumber(value);
        if (!v || !std::isfinite(*v)) throw FileError(path.string(), "'" + key + "' is not a number: " + value);
        return *v;
      };
      if (key == "image")
        image = value;
      else if (key == "resolution")
        resolution = number();
      else if (key == "negate")
        map.negate = value == "1" || value == "true";
      else if (key == "occupied_thresh")
        map.occupied_thresh = number();
      else if (key == "free_thresh")
        map.free_thresh = number();
      else if (key == "origin") {
        std::string list = value;
        list.erase(std::remove(list.begin(), list.end(), '['), list.end());
        list.erase(std::remove(list.begin(), list.end(), ']'), list.end());
        std::replace(list.begin(), list.end(), ',', ' ');
        std::istringstream nums(list);
        double xyz[3] = {0, 0, 0};
        int k = 0;
        std::string tok;
        while (nums >> tok && k < 3) {
          const auto v = io_internal::ParseNumber(tok);
          if (!v) throw FileError(path.string(), "origin must be [x, y, yaw]");
          xyz[k++] = *v;
        }
        if (k < 2) throw FileError(path.string(), "origin must be [x, y, yaw]");
        map.origin_x = xyz[0];
        map.origin_y = xyz[1];
        map.origin_yaw = xyz[2];
      }
    }
    if (image.empty()) throw FileError(path.string(), "no 'image' entry");
    if (!resolution) throw FileError(path.string(), "no 'resolution' entry");
    map.resolution_m = *resolution;
    map.image_path = fs::path(image).is_absolute() ? fs::path(image) : path.parent_path() / image;
    std::error_code ec;  // a name from the file may be too long or otherwise unusable: not an exception of its own
    if (!fs::exists(map.image_path, ec)) {
      throw FileError(path.string(), "its image " + map.image_path.string() +
                                         (ec ? " cannot be opened: " + ec.message() : " does not exist"));
    }
    map.image = ReadGreyImage(map.image_path);
  } else {
    if (!resolution_m)
      throw FileError(path.string(), "an image map needs its resolution (resolution_m: metres per pixel)");
    map.resolution_m = *resolution_m;
    map.image_path = path;
    if (!fs::exists(path)) throw FileError(path.string(), "no such file");
    map.image = ReadGreyImage(path);
  }
  if (!(map.resolution_m > 0.001 && map.resolution_m < 10)) {
    throw FileError(path.string(), "resolution must be between 0.001 and 10 m per pixel");
  }
  if (!(map.free_thresh >= 0 && map.free_thresh < map.occupied_thresh && map.occupied_thresh <= 1)) {
    throw FileError(path.string(), "need 0 <= free_thresh < occupied_thresh <= 1");
  }
  return map;
}

}  // namespace openplace
