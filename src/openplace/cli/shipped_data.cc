#include "openplace/cli/shipped_data.h"

#include <cstdlib>

#include "openplace/io/room_types.h"
#include "openplace/synth/catalogue.h"

namespace openplace::cli {

std::vector<std::filesystem::path> DataRoots() {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* dir = std::getenv("OPENPLACE_DATA_DIR"); dir != nullptr && *dir) roots.emplace_back(dir);
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    roots.push_back(exe.parent_path() / "data");
    roots.push_back(exe.parent_path().parent_path() / "data");
    roots.push_back(exe.parent_path().parent_path() / "share" / "openplace");
  }
#ifdef OPENPLACE_SOURCE_DATA_DIR
  roots.emplace_back(OPENPLACE_SOURCE_DATA_DIR);
#endif
  return roots;
}

std::optional<std::filesystem::path> FindDataFile(const std::filesystem::path& relative) {
  for (const auto& root : DataRoots()) {
    std::error_code error;
    const auto candidate = root / relative;
    if (std::filesystem::exists(candidate, error)) return candidate;
  }
  return std::nullopt;
}

std::optional<std::filesystem::path> ShippedCalibration(const std::string& name) {
  return FindDataFile(std::filesystem::path("calibration") / (name + ".json"));
}

std::optional<std::filesystem::path> ShippedShapePrior() {
  return FindDataFile(std::filesystem::path("priors") / "room_shape.json");
}

std::optional<std::filesystem::path> ShippedRegionNet() {
  return FindDataFile(std::filesystem::path("models") / "region_net" / "model.safetensors");
}

void UseShippedRegionNet(SegmentOptions& options) {
  if (!options.region_model.empty() || options.detector_kind == DetectorKind::kGeometric) return;
  if (const auto path = ShippedRegionNet()) options.region_model = path->string();
}

RoomContents CatalogueRoomContents() {
  RoomContents contents;
  for (const std::string& type : RoomTypes()) {
    const auto& rules = synth::FurnitureRules(type);
    auto& counts = contents.expected_count[type];
    for (const synth::FurnitureRule& rule : rules) {
      double expected = rule.probability * 0.5 * (rule.min_count + rule.max_count);
      if (!rule.group_with.empty()) {
        for (const synth::FurnitureRule& other : rules) {
          if (other.category == rule.group_with) {
            expected *= other.probability;
            break;
          }
        }
      }
      counts[rule.category] += expected;
    }
  }
  return contents;
}

void UseCatalogueRoomContents(SegmentOptions& options) {
  if (options.open_plan.enabled && options.room_contents.empty()) options.room_contents = CatalogueRoomContents();
}

}  // namespace openplace::cli
