#pragma once
// Turning a scene into a point cloud: uniform surface sampling, or a
// simulated terrestrial/handheld scanner (stations per room, ray casting, so
// only visible surfaces get points, density falls with distance and
// furniture casts occlusion shadows).
#include <cstdint>

#include "openplace/io/layout.h"
#include "openplace/io/point_cloud.h"
#include "openplace/synth/scene.h"
#include "openplace/util/logging.h"

namespace openplace::synth {

enum class SamplingMode { kScanner, kUniform };

struct SamplingOptions {
  SamplingMode mode = SamplingMode::kScanner;
  // Points per square metre of (sampleable) surface; used when
  // target_points is 0.
  double density_per_m2 = 400.0;
  // When > 0, the cloud is scaled to exactly this many points.
  uint64_t target_points = 0;
  double noise_m = 0.005;           // Gaussian noise, per axis
  double outlier_fraction = 0.001;  // scanner: mixed-pixel ghosts; uniform: stray points
  double station_area_m2 = 18.0;    // one scanner station per this much room area
  int max_stations_per_room = 4;
  double scanner_min_height_m = 1.1;
  double scanner_max_height_m = 1.7;
  double max_range_m = 30.0;
  int threads = 0;  // 0: all cores
  ProgressCallback progress;
  void Check() const;
};

// Deterministic for a seed, whatever the thread count. Points carry colour,
// the class id of the surface they were sampled from (0 for outliers) and
// its instance id.
PointCloud SampleScene(const Scene& scene, const BuildingLayout& layout, const SamplingOptions& options, uint64_t seed);

// Sum of the sampleable surface areas of the scene, in square metres.
double SampleableArea(const Scene& scene);

}  // namespace openplace::synth
