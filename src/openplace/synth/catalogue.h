#pragma once
// The synthetic world's vocabulary: semantic class ids, room types, and the
// furniture catalogue (each object category built from boxes and cylinders in
// its own unit frame, placed by room type).
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "openplace/io/point_cloud.h"
#include "openplace/io/room_types.h"

namespace openplace::synth {

// Structural class ids. Object categories follow from kFirstObjectClass on,
// in catalogue order, so a class id is stable for a given catalogue.
inline constexpr int kClassUnknown = 0;  // outliers: no surface
inline constexpr int kClassWall = 1;
inline constexpr int kClassFloor = 2;
inline constexpr int kClassCeiling = 3;
inline constexpr int kClassDoorFrame = 4;
inline constexpr int kClassWindow = 5;
inline constexpr int kFirstObjectClass = 6;

// The room types the generator draws are RoomTypes() (io/room_types.h), with
// their exact truth.json names.

enum class Placement {
  kWall,   // back against a wall
  kFree,   // free-standing, away from walls
  kOnTop,  // stands on the object placed before it (a tv on its stand)
};

enum class Material { kWoodLight, kWoodDark, kFabric, kMetal, kWhite, kCeramic, kBlack, kPlastic, kStone, kGreen };

// A part of an object, in the object's unit frame: x across its width (0..1),
// y from front (0) to back (1, against the wall), z from floor (0) to top (1).
struct PartSpec {
  bool cylinder = false;  // vertical cylinder inscribed in the part's box
  float x0, x1, y0, y1, z0, z1;
  Material material;
};

struct Range {
  float lo, hi;
};

struct CategorySpec {
  std::string name;
  Range width_m, depth_m, height_m;  // width along the wall, depth away from it
  Placement placement;
  std::vector<PartSpec> parts;
};

const std::vector<CategorySpec>& Catalogue();
// Class id of a category name, or nullopt.
std::optional<int> ClassOfCategory(std::string_view name);
const CategorySpec* FindCategory(std::string_view name);
// All class names: structure and every catalogue category.
std::map<int32_t, std::string> ClassNames();

// What a room of a type is furnished with, in placement order.
struct FurnitureRule {
  std::string category;
  float probability;  // chance of placing the first one
  int min_count, max_count;
  std::string group_with;  // placed next to the last object of this category
};
const std::vector<FurnitureRule>& FurnitureRules(std::string_view room_type);

// Base colour of a material (the generator adds variation).
Rgb8 MaterialColor(Material material);

}  // namespace openplace::synth
