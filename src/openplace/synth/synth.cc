#include "openplace/synth/synth.h"

#include <algorithm>
#include <set>

#include "openplace/io/ply.h"
#include "openplace/io/read.h"
#include "openplace/synth/catalogue.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/version.h"

namespace openplace::synth {

void SynthOptions::Check() const {
  sampling.Check();
  Require(interior_wall_thickness_m < 0 || (interior_wall_thickness_m >= 0.05 && interior_wall_thickness_m <= 0.5),
          "interior wall thickness must be in [0.05, 0.5] m");
  Require(exterior_wall_thickness_m < 0 || (exterior_wall_thickness_m >= 0.05 && exterior_wall_thickness_m <= 0.6),
          "exterior wall thickness must be in [0.05, 0.6] m");
}

namespace {

// Gives a layout read from a file what the scene needs: floors, a room type
// and reachability.
void CompleteLayout(BuildingLayout& layout, const FloorPlanOptions& plan, Rng& rng) {
  Require(!layout.rooms.empty(), "layout has no rooms");
  std::set<int> floor_ids;
  for (const RoomInfo& r : layout.rooms) floor_ids.insert(r.floor);
  for (int f : floor_ids) {
    if (layout.FindFloor(f) == nullptr) {
      Require(f >= 0 && f < 64, "layout floor index must be 0 to 63");
      const double z = f * 3.0;
      layout.floors.push_back({f, z, z + 2.7, {}});
      Log(LogLevel::kInfo, "layout gives no heights for floor ", f, "; using z ", z, " to ", z + 2.7, " m");
    }
  }
  std::sort(layout.floors.begin(), layout.floors.end(), [](const FloorInfo& a, const FloorInfo& b) { return a.index < b.index; });
  for (RoomInfo& r : layout.rooms) {
    if (r.type.empty()) r.type = "room";
    MakeCounterClockwise(r.polygon);
  }
  const size_t before = layout.doors.size();
  FloorPlanOptions doors = plan;
  doors.door_height_m = std::min(plan.door_height_m, 2.05);
  try {
    AddConnectingDoors(layout, doors, rng, 1.0);
  } catch (const Error& e) {
    Log(LogLevel::kWarning, "layout: ", e.what(), "; that room is left without a door");
  }
  if (layout.doors.size() > before) {
    Log(LogLevel::kInfo, "layout: added ", layout.doors.size() - before, " doors so that every room is reachable");
  }
}

}  // namespace

SynthResult Synthesize(const SynthOptions& options, const BuildingLayout* layout_in) {
  options.Check();
  SynthResult result;
  Rng plan_rng(DeriveSeed(options.seed, 1));
  if (layout_in == nullptr) {
    result.truth = GenerateFloorPlan(options.plan, plan_rng);
  } else {
    result.truth = *layout_in;
    CompleteLayout(result.truth, options.plan, plan_rng);
    if (result.truth.windows.empty()) AddWindows(result.truth, plan_rng);
  }
  Rng wall_rng(DeriveSeed(options.seed, 2));
  SceneOptions& scene_options = result.scene_options;
  scene_options.interior_wall_thickness_m =
      options.interior_wall_thickness_m > 0 ? options.interior_wall_thickness_m : wall_rng.Uniform(0.1, 0.18);
  scene_options.exterior_wall_thickness_m =
      options.exterior_wall_thickness_m > 0 ? options.exterior_wall_thickness_m : wall_rng.Uniform(0.2, 0.3);
  scene_options.ceiling = options.ceiling;
  // Layouts without objects are furnished by room type; imported plans that
  // list some fixtures ask for the rooms without any to be furnished too.
  const bool furnish_missing = result.truth.metadata.is_object() &&
                               result.truth.metadata.value("furnish", std::string()) == "rooms without objects";
  if (!result.truth.objects_given || furnish_missing) {
    FurnishOptions furnish;
    furnish.wall_half_thickness_m =
        0.5 * std::max(scene_options.interior_wall_thickness_m, scene_options.exterior_wall_thickness_m);
    Rng furnish_rng(DeriveSeed(options.seed, 3));
    FurnishRooms(result.truth, furnish, furnish_rng);
  }
  ReportProgress(options.sampling.progress, "building scene", 0.0);
  const Scene scene = BuildScene(result.truth, scene_options, DeriveSeed(options.seed, 4));
  result.cloud = SampleScene(scene, result.truth, options.sampling, DeriveSeed(options.seed, 5));
  result.cloud.class_names = scene.class_names;
  result.truth.metadata["generator"] = "openplace synth " + std::string(kVersion);
  result.truth.metadata["seed"] = options.seed;
  result.truth.metadata["sampling"] = options.sampling.mode == SamplingMode::kScanner ? "scanner" : "uniform";
  result.truth.metadata["points"] = result.cloud.size();
  result.truth.metadata["interior_wall_thickness_m"] = std::round(scene_options.interior_wall_thickness_m * 1000) / 1000;
  result.truth.metadata["exterior_wall_thickness_m"] = std::round(scene_options.exterior_wall_thickness_m * 1000) / 1000;
  result.truth.metadata["ceiling"] = options.ceiling;
  return result;
}

void WriteSynthOutput(const std::filesystem::path& dir, const SynthResult& result) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw FileError(dir.string(), "cannot create directory: " + error.message());
  WritePly(dir / "scan.ply", result.cloud);
  WriteClassNames(dir / "scan.labels.json", result.cloud.class_names);
  BuildingLayout truth = result.truth;
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [id, name] : result.cloud.class_names) classes[std::to_string(id)] = name;
  truth.metadata["classes"] = classes;
  WriteLayout(dir / "truth.json", truth);
}

}  // namespace openplace::synth
