#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace openplace {

struct ReadOptions {
  // Meshes (PLY with faces) are turned into points by area-weighted surface
  // sampling at this density, in points per square metre.
  double mesh_sample_density_per_m2 = 400.0;
  // Seed of the surface sampler (same seed, same points).
  uint64_t mesh_sample_seed = 1;
  // When false, a mesh's vertices are returned as the points.
  bool sample_meshes = true;
  // Upper bound on the points a read may produce; a file or a sampling
  // density that would exceed it is an error, not an out-of-memory.
  uint64_t max_points = 500'000'000;
  // Coordinates whose first value lies further than this from the origin
  // (in the file's units) are re-centred: PointCloud::offset.
  double recenter_beyond = 1e4;
  // Read class names from `<stem>.labels.json` beside the file when present.
  bool read_label_sidecar = true;

  void Check() const;
};

// What a read found, for `openplace info` and for warnings.
struct ReadReport {
  std::string format;                   // e.g. "ply binary_little_endian"
  std::vector<std::string> properties;  // e.g. "vertex.x float32"
  uint64_t vertex_count = 0;            // as declared by the file
  uint64_t face_count = 0;              // triangles after fan triangulation
  uint64_t dropped_nonfinite = 0;       // points with NaN/Inf coordinates dropped
  bool sampled_from_mesh = false;
  std::string label_property;  // name of the property read as label
  std::string label_sidecar;   // path of the class-name sidecar used
};

}  // namespace openplace
