#pragma once
// Importers of real floor plans into the layout schema (`openplace import`):
// R2V vector annotations, CubiCasa5K room-class rasters and the ipa room
// segmentation maps. docs/PLANS.md describes each source and what the
// importer makes of it.
#include <filesystem>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/plans/partition_openings.h"
#include "openplace/plans/raster_plan.h"

namespace openplace {

enum class PlanSource { kR2V, kCubiCasa, kIpa };
PlanSource ParsePlanSource(const std::string& name);  // "r2v" | "cubicasa" | "ipa"; throws Error
std::string PlanSourceName(PlanSource source);

struct ImportOptions {
  RasterPlanOptions raster;
  double cell_m = 0.05;            // raster cell for R2V and CubiCasa (ipa keeps its 0.05 m pixels)
  double door_width_m = 0.8;       // R2V scale: the lower-quartile door is this wide (with bathtub and toilet sizes)
  double wall_thickness_m = 0.15;  // CubiCasa scale, fallback: the typical wall is this thick
  // CubiCasa scale: the median bedroom has this area (the median room when
  // the plan has no bedroom: median_room_m2).
  double median_bedroom_m2 = 10.5;
  double median_room_m2 = 7.0;
  // CubiCasa: doors and windows from the plan's line drawing
  // (img_partition/<id>.png beside annotation/, partition_openings.h), used
  // when its walls agree with the raster's on at least min_wall_agreement of
  // their pixels. Off by default: the shipped shape prior and calibrations
  // were made from plans without them (docs/PLANS.md).
  bool partition_openings = false;
  double min_wall_agreement = 0.5;
  PartitionOpeningsOptions openings;
  void Check() const;
};

struct ImportedPlan {
  std::string name;       // file stem
  BuildingLayout layout;  // metadata: source, scale_m_per_px, scale_method, counts
  std::vector<std::string> notes;
};

// One plan file; throws FileError naming the file and the problem.
ImportedPlan ImportR2V(const std::filesystem::path& path, const ImportOptions& options = {});
ImportedPlan ImportCubiCasa(const std::filesystem::path& path, const ImportOptions& options = {});
// Any of <name>.png, <name>_furnitures.png, <name>_gt_segmentation.png; the
// siblings are found by name.
ImportedPlan ImportIpa(const std::filesystem::path& path, const ImportOptions& options = {});
ImportedPlan ImportPlan(PlanSource source, const std::filesystem::path& path, const ImportOptions& options = {});

// The plan files of a folder for a source, sorted (R2V: *.txt; CubiCasa:
// *.png, or annotation/*.png; ipa: one per building, the empty map).
std::vector<std::filesystem::path> PlanFiles(PlanSource source, const std::filesystem::path& folder);

}  // namespace openplace
