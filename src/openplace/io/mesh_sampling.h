#pragma once
// Turning a triangle mesh into a point cloud by area-weighted surface
// sampling, so meshes (e.g. Matterport3D-style house meshes) feed the same
// pipeline as scans.
#include <array>
#include <cstdint>
#include <vector>

#include "openplace/io/point_cloud.h"

namespace openplace {

struct TriangleMesh {
  PointCloud vertices;  // positions and optional attributes
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<int32_t> triangle_labels;     // empty or one per triangle
  std::vector<int32_t> triangle_instances;  // empty or one per triangle
};

struct MeshSamplingOptions {
  double density_per_m2 = 400.0;      // expected points per square metre of surface
  uint64_t seed = 1;                  // same seed, same points
  uint64_t max_points = 500'000'000;  // more expected points than this is an error
  void Check() const;
};

// Each triangle gets floor(area * density + u) points, u uniform in [0, 1),
// placed uniformly by barycentric sampling. Colours are interpolated from the
// vertices; labels and instances come from the triangle when it has them,
// else from the vertex with the largest barycentric weight.
PointCloud SampleMeshSurface(const TriangleMesh& mesh, const MeshSamplingOptions& options);

}  // namespace openplace
