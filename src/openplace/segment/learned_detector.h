#pragma once
// The learned room detectors (docs/SEGMENTATION.md, section 3b). Both run
// RegionNet on a floor's maps (density, border, combined
// and footprint, max-pooled to the network's cell size) and read its four
// per-cell class probabilities (outside, interior, boundary, door opening):
// - `learned`: rooms come from a seeded watershed on those probabilities
//   (seeds: components of confident interior; elevation 1 - P(interior);
//   the flood stays where P(outside) is low), then the usual polygon tracing;
// - `fused`: the cells the network reads as a boundary or a door opening are
//   added to the border map (Eq. 2) before the geometric detector runs, so it
//   also splits rooms that meet without a wall stub or a neck; its rooms then
//   grow into the cells the network reads as inside a room.
#include <memory>
#include <optional>
#include <string>

#include "openplace/segment/region_detector.h"
#include "openplace/segment/region_net.h"

namespace openplace {

struct LearnedDetectorOptions {
  double seed_interior = 0.6;       // learned: watershed seeds are cells with P(interior) at least this ...
  double seed_min_area_m2 = 0.3;    // ... in 4-connected components of at least this area
  double room_max_outside = 0.5;    // learned (and fused extents): cells with P(outside) below this belong to a room
  double min_region_area_m2 = 1.0;  // learned: smaller regions are dropped
  double fused_boundary = 0.5;      // fused: cells with P(boundary) + P(door) at least this become border cells
  bool fused_extent = true;         // fused: rooms then grow into the cells with P(outside) below room_max_outside
  void Check() const;
};

// Per-cell class probabilities on the maps' own grid (bilinear from the
// network's coarser cells).
struct CellProbabilities {
  Grid<float> outside, interior, boundary, door;
};

// The network's input for a floor: 4 planes at net_cell_m (max over k x k map
// cells, k = round(net_cell_m / cell_m)), quantised to 1/255 as the training
// data is (tools/make_region_dataset.py).
FeatureMap RegionNetInput(const FloorMaps& maps, double net_cell_m, int* pool = nullptr);
CellProbabilities PredictCells(const RegionNet& net, const FloorMaps& maps);

// Grows `labels` (0: none) into the cells where `allowed` is 1, by a
// watershed over 1 - P(interior) from the labelled cells.
void FloodByInterior(LabelGrid& labels, const Grid<float>& interior, const Grid<uint8_t>& allowed);

// Seeded watershed on the probabilities (see above): labels 1..n and each
// region's mean P(interior) as its score.
DetectedRegions RoomsFromProbabilities(const CellProbabilities& p, const LearnedDetectorOptions& options);

class LearnedRegionDetector : public RegionDetector {
 public:
  LearnedRegionDetector(std::shared_ptr<const RegionNet> net, LearnedDetectorOptions options = {});
  std::string Name() const override { return "learned"; }
  DetectedRegions Detect(const FloorMaps& maps) const override;

 private:
  std::shared_ptr<const RegionNet> net_;
  LearnedDetectorOptions options_;
};

class FusedRegionDetector : public RegionDetector {
 public:
  FusedRegionDetector(std::shared_ptr<const RegionNet> net, GeometricDetectorOptions geometric,
                      LearnedDetectorOptions options = {});
  std::string Name() const override { return "fused"; }
  DetectedRegions Detect(const FloorMaps& maps) const override;

 private:
  std::shared_ptr<const RegionNet> net_;
  GeometricRegionDetector geometric_;
  LearnedDetectorOptions options_;
};

}  // namespace openplace
