#include "openplace/synth/catalogue.h"

#include <array>
#include <iterator>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"

namespace openplace::synth {

// catalogue.json, embedded by CMake (catalogue_json.cc.in).
extern const char kCatalogueJson[];

namespace {
using M = Material;
using json = nlohmann::json;

constexpr EnumName<Material> kMaterialNames[] = {
    {M::kWoodLight, "wood_light"}, {M::kWoodDark, "wood_dark"}, {M::kFabric, "fabric"}, {M::kMetal, "metal"},
    {M::kWhite, "white"},          {M::kCeramic, "ceramic"},    {M::kBlack, "black"},   {M::kPlastic, "plastic"},
    {M::kStone, "stone"},          {M::kGreen, "green"}};
constexpr size_t kMaterialCount = std::size(kMaterialNames);
constexpr EnumName<Placement> kPlacementNames[] = {
    {Placement::kWall, "wall"}, {Placement::kFree, "free"}, {Placement::kOnTop, "on_top"}};

Range RangeFromJson(const json& j) {
  const Range r{j.at(0).get<float>(), j.at(1).get<float>()};
  Require(j.size() == 2 && r.lo > 0 && r.lo <= r.hi, "a size range is [lo, hi] with 0 < lo <= hi");
  return r;
}

// ["box" | "cylinder", x0, x1, y0, y1, z0, z1, material], in the object's
// unit frame (PartSpec).
PartSpec PartFromJson(const json& j) {
  Require(j.size() == 8, "a part is [shape, x0, x1, y0, y1, z0, z1, material]");
  const std::string shape = j.at(0).get<std::string>();
  Require(shape == "box" || shape == "cylinder", "a part's shape is box or cylinder");
  PartSpec part;
  part.cylinder = shape == "cylinder";
  float* bounds[] = {&part.x0, &part.x1, &part.y0, &part.y1, &part.z0, &part.z1};
  for (int k = 0; k < 6; ++k) {
    *bounds[k] = j.at(1 + k).get<float>();
    // A part may stand proud of the object's box (burners on a stove top).
    Require(*bounds[k] >= 0 && *bounds[k] <= 1.5f, "part bounds lie in [0, 1.5] of the unit frame");
  }
  Require(part.x0 <= part.x1 && part.y0 <= part.y1 && part.z0 <= part.z1, "a part's bounds are ordered lo, hi");
  part.material = ParseEnumName<Material>(kMaterialNames, j.at(7).get<std::string>(), "material");
  return part;
}

CategorySpec CategoryFromJson(const json& j) {
  CategorySpec c;
  c.name = j.at("name").get<std::string>();
  c.width_m = RangeFromJson(j.at("width_m"));
  c.depth_m = RangeFromJson(j.at("depth_m"));
  c.height_m = RangeFromJson(j.at("height_m"));
  c.placement = ParseEnumName<Placement>(kPlacementNames, j.at("placement").get<std::string>(), "placement");
  for (const json& part : j.at("parts")) c.parts.push_back(PartFromJson(part));
  Require(!c.parts.empty(), "a category has at least one part");
  return c;
}

// [category, probability, min_count, max_count] or [..., group_with].
FurnitureRule RuleFromJson(const json& j) {
  Require(j.size() == 4 || j.size() == 5, "a furniture rule is [category, probability, min, max(, group_with)]");
  FurnitureRule rule{j.at(0).get<std::string>(), j.at(1).get<float>(), j.at(2).get<int>(), j.at(3).get<int>(),
                     j.size() == 5 ? j.at(4).get<std::string>() : std::string()};
  Require(rule.probability > 0 && rule.probability <= 1, "a rule's probability lies in (0, 1]");
  Require(rule.min_count >= 1 && rule.min_count <= rule.max_count, "a rule's counts are 1 <= min <= max");
  return rule;
}

struct ParsedCatalogue {
  std::array<Rgb8, kMaterialCount> colors{};  // by Material
  std::vector<CategorySpec> categories;
  std::unordered_map<std::string, std::vector<FurnitureRule>> rules;  // by room type
};

// The embedded catalogue is part of the program: a bad one is a build error
// that the tests catch, reported as an Error naming what is wrong.
ParsedCatalogue ParseCatalogue() {
  ParsedCatalogue out;
  try {
    const json j = json::parse(kCatalogueJson);
    std::array<bool, kMaterialCount> colored{};
    for (const auto& [name, rgb] : j.at("materials").items()) {
      const auto m = static_cast<size_t>(ParseEnumName<Material>(kMaterialNames, name, "material"));
      Require(rgb.size() == 3, "a material's colour is [r, g, b]");
      uint8_t channel[3];
      for (int c = 0; c < 3; ++c) {
        const int v = rgb.at(c).get<int>();
        Require(v >= 0 && v <= 255, "colour channels lie in 0-255");
        channel[c] = static_cast<uint8_t>(v);
      }
      out.colors[m] = {channel[0], channel[1], channel[2]};
      colored[m] = true;
    }
    for (size_t m = 0; m < kMaterialCount; ++m) Require(colored[m], "every material has a colour");
    for (const json& c : j.at("categories")) out.categories.push_back(CategoryFromJson(c));
    for (const json& room : j.at("furniture")) {
      auto& rules = out.rules[room.at("room_type").get<std::string>()];
      for (const json& rule : room.at("rules")) rules.push_back(RuleFromJson(rule));
    }
  } catch (const std::exception& e) {
    throw Error(std::string("the built-in furniture catalogue (synth/catalogue.json) is malformed: ") + e.what());
  }
  return out;
}

const ParsedCatalogue& Parsed() {
  static const ParsedCatalogue parsed = ParseCatalogue();
  return parsed;
}

}  // namespace

// Class ids follow the file's order (kFirstObjectClass + index): new categories go last.
const std::vector<CategorySpec>& Catalogue() { return Parsed().categories; }

const std::vector<FurnitureRule>& FurnitureRules(std::string_view room_type) {
  static const std::vector<FurnitureRule> none;
  const auto& rules = Parsed().rules;
  const auto it = rules.find(std::string(room_type));
  return it == rules.end() ? none : it->second;
}

const CategorySpec* FindCategory(std::string_view name) {
  for (const CategorySpec& c : Catalogue()) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::optional<int> ClassOfCategory(std::string_view name) {
  const auto& cat = Catalogue();
  for (size_t i = 0; i < cat.size(); ++i) {
    if (cat[i].name == name) return kFirstObjectClass + static_cast<int>(i);
  }
  return std::nullopt;
}

std::map<int32_t, std::string> ClassNames() {
  std::map<int32_t, std::string> names = {{kClassUnknown, "unknown"},      {kClassWall, "wall"},
                                          {kClassFloor, "floor"},          {kClassCeiling, "ceiling"},
                                          {kClassDoorFrame, "door frame"}, {kClassWindow, "window"}};
  const auto& cat = Catalogue();
  for (size_t i = 0; i < cat.size(); ++i) names[kFirstObjectClass + static_cast<int>(i)] = cat[i].name;
  return names;
}

Rgb8 MaterialColor(Material m) { return Parsed().colors[static_cast<size_t>(m)]; }

}  // namespace openplace::synth
