#include "openplace/synth/catalogue.h"

#include <unordered_map>

namespace openplace::synth {

namespace {
using M = Material;
// Shorthands for common shapes.
PartSpec Box(float x0, float x1, float y0, float y1, float z0, float z1, M m) {
  return {false, x0, x1, y0, y1, z0, z1, m};
}
PartSpec Cyl(float x0, float x1, float y0, float y1, float z0, float z1, M m) {
  return {true, x0, x1, y0, y1, z0, z1, m};
}
// Four legs and a top: tables, desks, stools.
std::vector<PartSpec> Table(M top, M legs, float top_thickness = 0.06f) {
  const float l = 0.06f, z = 1 - top_thickness;
  return {Box(0, 1, 0, 1, z, 1, top), Box(0.02f, 0.02f + l, 0.03f, 0.03f + l, 0, z, legs),
          Box(0.98f - l, 0.98f, 0.03f, 0.03f + l, 0, z, legs), Box(0.02f, 0.02f + l, 0.97f - l, 0.97f, 0, z, legs),
          Box(0.98f - l, 0.98f, 0.97f - l, 0.97f, 0, z, legs)};
}
std::vector<PartSpec> Chair(M seat, M frame) {
  return {Box(0, 1, 0, 0.9f, 0.42f, 0.5f, seat),           Box(0, 1, 0.88f, 1, 0.42f, 1, frame),
          Box(0.02f, 0.1f, 0.02f, 0.1f, 0, 0.42f, frame),  Box(0.9f, 0.98f, 0.02f, 0.1f, 0, 0.42f, frame),
          Box(0.02f, 0.1f, 0.88f, 0.98f, 0, 0.42f, frame), Box(0.9f, 0.98f, 0.88f, 0.98f, 0, 0.42f, frame)};
}
std::vector<PartSpec> Cabinet(M body, M front) {
  return {Box(0, 1, 0.03f, 1, 0, 1, body), Box(0.02f, 0.98f, 0, 0.03f, 0.05f, 0.97f, front)};
}
}  // namespace

namespace {

// Furniture: beds and what stands beside them.
std::vector<CategorySpec> SleepingCategories() {
  return {
      {"bed",
       {1.4f, 1.8f},
       {1.95f, 2.1f},
       {0.9f, 1.1f},
       Placement::kWall,
       {Box(0, 1, 0, 0.97f, 0, 0.3f, M::kWoodLight), Box(0.02f, 0.98f, 0.02f, 0.95f, 0.3f, 0.5f, M::kWhite),
        Box(0.05f, 0.95f, 0.75f, 0.92f, 0.5f, 0.58f, M::kFabric), Box(0, 1, 0.97f, 1, 0, 1, M::kWoodLight)}},
      {"nightstand",
       {0.4f, 0.55f},
       {0.35f, 0.45f},
       {0.45f, 0.6f},
       Placement::kWall,
       Cabinet(M::kWoodLight, M::kWoodDark)},
      {"wardrobe",
       {1.0f, 2.0f},
       {0.55f, 0.65f},
       {1.9f, 2.2f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 1, M::kWoodLight), Box(0.01f, 0.495f, 0, 0.02f, 0.02f, 0.99f, M::kWhite),
        Box(0.505f, 0.99f, 0, 0.02f, 0.02f, 0.99f, M::kWhite)}},
      {"dresser",
       {0.8f, 1.4f},
       {0.45f, 0.55f},
       {0.75f, 0.95f},
       Placement::kWall,
       {Box(0, 1, 0.03f, 1, 0, 1, M::kWoodDark), Box(0.02f, 0.98f, 0, 0.03f, 0.05f, 0.32f, M::kWoodLight),
        Box(0.02f, 0.98f, 0, 0.03f, 0.35f, 0.63f, M::kWoodLight),
        Box(0.02f, 0.98f, 0, 0.03f, 0.66f, 0.95f, M::kWoodLight)}},
  };
}

// Furniture: desks and books.
std::vector<CategorySpec> WorkCategories() {
  return {
      {"desk",
       {1.2f, 1.6f},
       {0.6f, 0.8f},
       {0.72f, 0.76f},
       Placement::kWall,
       {Box(0, 1, 0, 1, 0.95f, 1, M::kWoodLight), Box(0, 0.04f, 0.05f, 1, 0, 0.95f, M::kMetal),
        Box(0.96f, 1, 0.05f, 1, 0, 0.95f, M::kMetal), Box(0.04f, 0.96f, 0.95f, 1, 0.4f, 0.95f, M::kMetal)}},
      {"office chair",
       {0.55f, 0.65f},
       {0.55f, 0.65f},
       {0.95f, 1.15f},
       Placement::kFree,
       {Cyl(0.1f, 0.9f, 0.1f, 0.9f, 0, 0.06f, M::kBlack), Cyl(0.45f, 0.55f, 0.45f, 0.55f, 0.06f, 0.42f, M::kMetal),
        Box(0.05f, 0.95f, 0.05f, 0.85f, 0.42f, 0.5f, M::kFabric), Box(0.1f, 0.9f, 0.85f, 0.95f, 0.5f, 1, M::kFabric)}},
      {"bookshelf",
       {0.8f, 1.2f},
       {0.3f, 0.4f},
       {1.6f, 2.1f},
       Placement::kWall,
       {Box(0, 0.04f, 0, 1, 0, 1, M::kWoodDark), Box(0.96f, 1, 0, 1, 0, 1, M::kWoodDark),
        Box(0, 1, 0.95f, 1, 0, 1, M::kWoodDark), Box(0.04f, 0.96f, 0, 0.95f, 0, 0.03f, M::kWoodDark),
        Box(0.04f, 0.96f, 0, 0.95f, 0.32f, 0.35f, M::kWoodDark),
        Box(0.04f, 0.96f, 0, 0.95f, 0.65f, 0.68f, M::kWoodDark), Box(0.04f, 0.96f, 0, 0.95f, 0.97f, 1, M::kWoodDark),
        Box(0.06f, 0.9f, 0.2f, 0.95f, 0.35f, 0.6f, M::kFabric),
        Box(0.1f, 0.8f, 0.25f, 0.95f, 0.68f, 0.9f, M::kPlastic)}},
  };
}

// Furniture: seating and television.
std::vector<CategorySpec> LivingCategories() {
  return {
      {"sofa",
       {1.8f, 2.4f},
       {0.85f, 0.95f},
       {0.8f, 0.9f},
       Placement::kWall,
       {Box(0, 1, 0, 0.8f, 0, 0.5f, M::kFabric), Box(0, 1, 0.75f, 1, 0, 1, M::kFabric),
        Box(0, 0.1f, 0, 0.8f, 0.5f, 0.75f, M::kFabric), Box(0.9f, 1, 0, 0.8f, 0.5f, 0.75f, M::kFabric)}},
      {"armchair",
       {0.75f, 0.9f},
       {0.8f, 0.9f},
       {0.8f, 0.95f},
       Placement::kFree,
       {Box(0, 1, 0, 0.8f, 0, 0.5f, M::kFabric), Box(0, 1, 0.75f, 1, 0, 1, M::kFabric),
        Box(0, 0.15f, 0, 0.8f, 0.5f, 0.7f, M::kFabric), Box(0.85f, 1, 0, 0.8f, 0.5f, 0.7f, M::kFabric)}},
      {"coffee table",
       {0.9f, 1.2f},
       {0.5f, 0.7f},
       {0.4f, 0.45f},
       Placement::kFree,
       Table(M::kWoodDark, M::kWoodDark, 0.12f)},
      {"tv stand", {1.2f, 1.8f}, {0.4f, 0.5f}, {0.45f, 0.55f}, Placement::kWall, Cabinet(M::kWoodDark, M::kBlack)},
      {"tv",
       {0.9f, 1.4f},
       {0.08f, 0.12f},
       {0.55f, 0.8f},
       Placement::kOnTop,
       {Box(0.35f, 0.65f, 0.2f, 0.8f, 0, 0.08f, M::kBlack), Box(0, 1, 0, 1, 0.08f, 1, M::kBlack)}},
  };
}

// Furniture: dining and cooking.
std::vector<CategorySpec> KitchenCategories() {
  return {
      {"dining table",
       {1.4f, 2.0f},
       {0.8f, 1.0f},
       {0.73f, 0.77f},
       Placement::kFree,
       Table(M::kWoodLight, M::kWoodLight)},
      {"chair", {0.42f, 0.48f}, {0.45f, 0.52f}, {0.85f, 0.95f}, Placement::kFree, Chair(M::kWoodLight, M::kWoodDark)},
      {"counter",
       {0.8f, 1.6f},
       {0.6f, 0.62f},
       {0.88f, 0.92f},
       Placement::kWall,
       {Box(0, 1, 0.05f, 1, 0, 0.95f, M::kWhite), Box(0, 1, 0, 1, 0.95f, 1, M::kStone)}},
      {"stove",
       {0.6f, 0.6f},
       {0.6f, 0.62f},
       {0.88f, 0.92f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 0.97f, M::kMetal), Box(0.02f, 0.98f, 0, 0.02f, 0.1f, 0.7f, M::kBlack),
        Box(0, 1, 0, 1, 0.97f, 1, M::kBlack), Cyl(0.1f, 0.4f, 0.1f, 0.4f, 1, 1.02f, M::kMetal),
        Cyl(0.6f, 0.9f, 0.6f, 0.9f, 1, 1.02f, M::kMetal)}},
      {"refrigerator",
       {0.6f, 0.75f},
       {0.65f, 0.72f},
       {1.7f, 1.95f},
       Placement::kWall,
       {Box(0, 1, 0.03f, 1, 0, 1, M::kWhite), Box(0.01f, 0.99f, 0, 0.03f, 0.62f, 0.99f, M::kMetal),
        Box(0.01f, 0.99f, 0, 0.03f, 0.01f, 0.6f, M::kMetal)}},
      {"sink",
       {0.8f, 1.0f},
       {0.6f, 0.62f},
       {0.88f, 0.92f},
       Placement::kWall,
       {Box(0, 1, 0.05f, 1, 0, 0.95f, M::kWhite), Box(0, 1, 0, 1, 0.95f, 1, M::kStone),
        Box(0.2f, 0.8f, 0.15f, 0.75f, 1, 1.03f, M::kMetal), Cyl(0.47f, 0.53f, 0.8f, 0.86f, 1, 1.3f, M::kMetal)}},
      {"dishwasher",
       {0.6f, 0.6f},
       {0.6f, 0.62f},
       {0.85f, 0.9f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 1, M::kMetal), Box(0.02f, 0.98f, 0, 0.02f, 0.05f, 0.95f, M::kWhite)}},
  };
}

// Furniture: bathrooms and laundry machines.
std::vector<CategorySpec> WetRoomCategories() {
  return {
      {"toilet",
       {0.38f, 0.42f},
       {0.65f, 0.72f},
       {0.75f, 0.85f},
       Placement::kWall,
       {Cyl(0.05f, 0.95f, 0.05f, 0.65f, 0, 0.5f, M::kCeramic), Box(0.1f, 0.9f, 0.6f, 1, 0, 1, M::kCeramic)}},
      {"bathtub",
       {1.6f, 1.8f},
       {0.7f, 0.8f},
       {0.55f, 0.6f},
       Placement::kWall,
       {Box(0, 1, 0, 0.08f, 0, 1, M::kCeramic), Box(0, 1, 0.92f, 1, 0, 1, M::kCeramic),
        Box(0, 0.06f, 0.08f, 0.92f, 0, 1, M::kCeramic), Box(0.94f, 1, 0.08f, 0.92f, 0, 1, M::kCeramic),
        Box(0.06f, 0.94f, 0.08f, 0.92f, 0, 0.3f, M::kCeramic)}},
      {"shower",
       {0.8f, 1.0f},
       {0.8f, 1.0f},
       {2.0f, 2.1f},
       Placement::kWall,
       {Box(0, 1, 0, 1, 0, 0.04f, M::kCeramic), Box(0, 0.02f, 0, 1, 0.04f, 1, M::kPlastic),
        Box(0, 0.6f, 0, 0.02f, 0.04f, 1, M::kPlastic), Cyl(0.45f, 0.55f, 0.85f, 0.95f, 0.85f, 0.9f, M::kMetal)}},
      {"washbasin",
       {0.5f, 0.7f},
       {0.4f, 0.5f},
       {0.82f, 0.88f},
       Placement::kWall,
       {Box(0.3f, 0.7f, 0.5f, 1, 0, 0.85f, M::kCeramic), Box(0, 1, 0, 1, 0.85f, 1, M::kCeramic)}},
      {"washing machine",
       {0.6f, 0.6f},
       {0.55f, 0.6f},
       {0.85f, 0.85f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 1, M::kWhite), Cyl(0.2f, 0.8f, 0, 0.04f, 0.25f, 0.75f, M::kBlack)}},
      {"dryer",
       {0.6f, 0.6f},
       {0.55f, 0.6f},
       {0.85f, 0.85f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 1, M::kWhite), Box(0.15f, 0.85f, 0, 0.02f, 0.3f, 0.7f, M::kPlastic)}},
  };
}

// Furniture: shelves, cabinets, boards.
std::vector<CategorySpec> StorageCategories() {
  return {
      {"shelf",
       {0.6f, 1.2f},
       {0.3f, 0.45f},
       {1.5f, 2.0f},
       Placement::kWall,
       {Box(0, 0.03f, 0, 1, 0, 1, M::kMetal), Box(0.97f, 1, 0, 1, 0, 1, M::kMetal),
        Box(0, 1, 0, 1, 0.05f, 0.08f, M::kWoodLight), Box(0, 1, 0, 1, 0.4f, 0.43f, M::kWoodLight),
        Box(0, 1, 0, 1, 0.7f, 0.73f, M::kWoodLight), Box(0, 1, 0, 1, 0.97f, 1, M::kWoodLight),
        Box(0.1f, 0.6f, 0.1f, 0.9f, 0.43f, 0.6f, M::kPlastic)}},
      {"cabinet", {0.6f, 1.2f}, {0.4f, 0.5f}, {0.8f, 1.2f}, Placement::kWall, Cabinet(M::kWhite, M::kWoodLight)},
      {"filing cabinet",
       {0.4f, 0.5f},
       {0.6f, 0.65f},
       {1.0f, 1.35f},
       Placement::kWall,
       {Box(0, 1, 0.02f, 1, 0, 1, M::kMetal), Box(0.03f, 0.97f, 0, 0.02f, 0.03f, 0.32f, M::kPlastic),
        Box(0.03f, 0.97f, 0, 0.02f, 0.35f, 0.65f, M::kPlastic),
        Box(0.03f, 0.97f, 0, 0.02f, 0.68f, 0.97f, M::kPlastic)}},
      {"whiteboard",
       {1.2f, 2.0f},
       {0.04f, 0.05f},
       {2.0f, 2.1f},
       Placement::kWall,
       {Box(0, 1, 0, 1, 0.45f, 1, M::kWhite)}},
  };
}

// Furniture: plants, lamps, rugs and the entrance's racks.
std::vector<CategorySpec> DecorCategories() {
  return {
      {"plant",
       {0.35f, 0.5f},
       {0.35f, 0.5f},
       {0.8f, 1.5f},
       Placement::kFree,
       {Cyl(0.2f, 0.8f, 0.2f, 0.8f, 0, 0.3f, M::kCeramic), Cyl(0, 1, 0, 1, 0.3f, 1, M::kGreen)}},
      {"floor lamp",
       {0.3f, 0.4f},
       {0.3f, 0.4f},
       {1.5f, 1.8f},
       Placement::kFree,
       {Cyl(0.1f, 0.9f, 0.1f, 0.9f, 0, 0.02f, M::kMetal), Cyl(0.45f, 0.55f, 0.45f, 0.55f, 0.02f, 0.8f, M::kMetal),
        Cyl(0, 1, 0, 1, 0.8f, 1, M::kWhite)}},
      {"rug", {1.4f, 2.4f}, {1.0f, 1.7f}, {0.01f, 0.015f}, Placement::kFree, {Box(0, 1, 0, 1, 0, 1, M::kFabric)}},
      {"shoe rack",
       {0.6f, 1.0f},
       {0.3f, 0.35f},
       {0.5f, 0.9f},
       Placement::kWall,
       {Box(0, 1, 0, 1, 0, 0.04f, M::kWoodDark), Box(0, 1, 0, 1, 0.48f, 0.52f, M::kWoodDark),
        Box(0, 1, 0, 1, 0.96f, 1, M::kWoodDark), Box(0, 0.04f, 0, 1, 0, 1, M::kWoodDark),
        Box(0.96f, 1, 0, 1, 0, 1, M::kWoodDark), Box(0.1f, 0.8f, 0.1f, 0.9f, 0.04f, 0.2f, M::kBlack)}},
      {"coat rack",
       {0.4f, 0.5f},
       {0.4f, 0.5f},
       {1.7f, 1.85f},
       Placement::kFree,
       {Cyl(0.1f, 0.9f, 0.1f, 0.9f, 0, 0.03f, M::kWoodDark), Cyl(0.44f, 0.56f, 0.44f, 0.56f, 0, 1, M::kWoodDark),
        Cyl(0.2f, 0.8f, 0.2f, 0.8f, 0.6f, 0.9f, M::kFabric)}},
  };
}

// Furniture: added after the others (kept last, so that the earlier class ids stay).
std::vector<CategorySpec> LaterCategories() {
  return {
      {"laundry basket",
       {0.4f, 0.5f},
       {0.35f, 0.45f},
       {0.5f, 0.6f},
       Placement::kFree,
       {Cyl(0, 1, 0, 1, 0, 1, M::kPlastic)}},
      {"ironing board",
       {1.2f, 1.3f},
       {0.35f, 0.4f},
       {0.85f, 0.9f},
       Placement::kWall,
       {Box(0, 1, 0, 1, 0.95f, 1, M::kFabric), Box(0.3f, 0.35f, 0.3f, 0.7f, 0, 0.95f, M::kMetal),
        Box(0.65f, 0.7f, 0.3f, 0.7f, 0, 0.95f, M::kMetal)}},
      {"trash bin", {0.3f, 0.4f}, {0.3f, 0.4f}, {0.4f, 0.65f}, Placement::kFree, {Cyl(0, 1, 0, 1, 0, 1, M::kMetal)}},
      {"kitchen island",
       {1.2f, 1.8f},
       {0.8f, 1.0f},
       {0.9f, 0.92f},
       Placement::kFree,
       {Box(0.03f, 0.97f, 0.03f, 0.97f, 0, 0.95f, M::kWoodLight), Box(0, 1, 0, 1, 0.95f, 1, M::kStone)}},
      {"stool",
       {0.35f, 0.4f},
       {0.35f, 0.4f},
       {0.6f, 0.75f},
       Placement::kFree,
       {Cyl(0, 1, 0, 1, 0.92f, 1, M::kWoodDark), Cyl(0.4f, 0.6f, 0.4f, 0.6f, 0, 0.92f, M::kMetal)}},
  };
}

}  // namespace

// Class ids follow this order (kFirstObjectClass + index): new categories go last.
const std::vector<CategorySpec>& Catalogue() {
  static const std::vector<CategorySpec> catalogue = [] {
    std::vector<CategorySpec> all;
    for (const std::vector<CategorySpec>& group :
         {SleepingCategories(), WorkCategories(), LivingCategories(), KitchenCategories(), WetRoomCategories(),
          StorageCategories(), DecorCategories(), LaterCategories()}) {
      all.insert(all.end(), group.begin(), group.end());
    }
    return all;
  }();
  return catalogue;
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

const std::vector<FurnitureRule>& FurnitureRules(std::string_view room_type) {
  static const std::unordered_map<std::string, std::vector<FurnitureRule>> rules = {
      {"bedroom",
       {{"bed", 1.0f, 1, 1, ""},
        {"nightstand", 0.8f, 1, 2, "bed"},
        {"wardrobe", 0.9f, 1, 1, ""},
        {"dresser", 0.4f, 1, 1, ""},
        {"desk", 0.3f, 1, 1, ""},
        {"office chair", 1.0f, 1, 1, "desk"},
        {"floor lamp", 0.3f, 1, 1, ""},
        {"plant", 0.25f, 1, 1, ""},
        {"rug", 0.3f, 1, 1, ""}}},
      {"bathroom",
       {{"toilet", 1.0f, 1, 1, ""},
        {"washbasin", 1.0f, 1, 1, ""},
        {"bathtub", 0.5f, 1, 1, ""},
        {"shower", 0.6f, 1, 1, ""},
        {"cabinet", 0.3f, 1, 1, ""},
        {"trash bin", 0.5f, 1, 1, ""}}},
      {"kitchen",
       {{"refrigerator", 1.0f, 1, 1, ""},
        {"stove", 1.0f, 1, 1, ""},
        {"sink", 1.0f, 1, 1, ""},
        {"counter", 1.0f, 1, 3, ""},
        {"dishwasher", 0.6f, 1, 1, ""},
        {"kitchen island", 0.3f, 1, 1, ""},
        {"stool", 1.0f, 1, 2, "kitchen island"},
        {"trash bin", 0.6f, 1, 1, ""}}},
      {"dining room",
       {{"dining table", 1.0f, 1, 1, ""},
        {"chair", 1.0f, 4, 6, "dining table"},
        {"cabinet", 0.5f, 1, 1, ""},
        {"plant", 0.3f, 1, 1, ""}}},
      {"living room",
       {{"sofa", 1.0f, 1, 1, ""},
        {"coffee table", 0.9f, 1, 1, "sofa"},
        {"tv stand", 0.9f, 1, 1, ""},
        {"tv", 1.0f, 1, 1, "tv stand"},
        {"armchair", 0.6f, 1, 2, ""},
        {"bookshelf", 0.6f, 1, 1, ""},
        {"floor lamp", 0.5f, 1, 1, ""},
        {"plant", 0.5f, 1, 2, ""},
        {"rug", 0.4f, 1, 1, ""}}},
      {"office",
       {{"desk", 1.0f, 1, 2, ""},
        {"office chair", 1.0f, 1, 1, "desk"},
        {"bookshelf", 0.7f, 1, 2, ""},
        {"filing cabinet", 0.6f, 1, 1, ""},
        {"whiteboard", 0.3f, 1, 1, ""},
        {"plant", 0.4f, 1, 1, ""}}},
      {"corridor", {{"shoe rack", 0.3f, 1, 1, ""}, {"coat rack", 0.3f, 1, 1, ""}, {"plant", 0.2f, 1, 1, ""}}},
      {"laundry room",
       {{"washing machine", 1.0f, 1, 1, ""},
        {"dryer", 0.7f, 1, 1, ""},
        {"shelf", 0.5f, 1, 1, ""},
        {"laundry basket", 0.6f, 1, 1, ""},
        {"ironing board", 0.3f, 1, 1, ""}}},
      {"closet", {{"shelf", 1.0f, 1, 2, ""}, {"coat rack", 0.3f, 1, 1, ""}, {"laundry basket", 0.3f, 1, 1, ""}}},
  };
  static const std::vector<FurnitureRule> none;
  const auto it = rules.find(std::string(room_type));
  return it == rules.end() ? none : it->second;
}

Rgb8 MaterialColor(Material m) {
  switch (m) {
    case M::kWoodLight:
      return {196, 160, 112};
    case M::kWoodDark:
      return {112, 76, 48};
    case M::kFabric:
      return {120, 128, 150};
    case M::kMetal:
      return {168, 170, 176};
    case M::kWhite:
      return {236, 234, 228};
    case M::kCeramic:
      return {245, 245, 242};
    case M::kBlack:
      return {30, 30, 34};
    case M::kPlastic:
      return {90, 140, 190};
    case M::kStone:
      return {110, 110, 105};
    case M::kGreen:
      return {60, 130, 55};
  }
  return {128, 128, 128};
}

}  // namespace openplace::synth
