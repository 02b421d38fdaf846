#include "openplace/io/mesh_sampling.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "openplace/util/error.h"
#include "openplace/util/memory.h"
#include "openplace/util/random.h"

namespace openplace {

void MeshSamplingOptions::Check() const {
  Require(std::isfinite(density_per_m2) && density_per_m2 > 0,
          "mesh sampling density must be positive (got " + std::to_string(density_per_m2) + ")");
}

PointCloud SampleMeshSurface(const TriangleMesh& mesh, const MeshSamplingOptions& options) {
  options.Check();
  const PointCloud& v = mesh.vertices;
  const size_t nt = mesh.triangles.size();
  // First pass: areas and counts, so the output is allocated once and the
  // total is checked before any allocation.
  std::vector<uint32_t> counts(nt);
  Rng rng(options.seed);
  uint64_t total = 0;
  for (size_t t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d a = v.positions[tri[0]].cast<double>();
    const Eigen::Vector3d b = v.positions[tri[1]].cast<double>();
    const Eigen::Vector3d c = v.positions[tri[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const double expected = std::isfinite(area) ? area * options.density_per_m2 : 0.0;
    if (expected > static_cast<double>(options.max_points)) {
      throw Error("mesh sampling would produce more than " + std::to_string(options.max_points) +
                  " points; lower the sampling density");
    }
    counts[t] = static_cast<uint32_t>(std::floor(expected + rng.Uniform()));
    total += counts[t];
    if (total > options.max_points) {
      throw Error("mesh sampling would produce more than " + std::to_string(options.max_points) +
                  " points; lower the sampling density");
    }
  }
  {
    const uint64_t per_point = 12 + (v.has_colors() ? 3 : 0) +
                               ((!mesh.triangle_labels.empty() || v.has_labels()) ? 4 : 0) +
                               ((!mesh.triangle_instances.empty() || v.has_instances()) ? 4 : 0);
    CheckMemoryBudget(total * per_point, "sampling the mesh at " +
                                             std::to_string(static_cast<long long>(options.density_per_m2)) +
                                             " points per m^2 (" + std::to_string(total) + " points)");
  }
  PointCloud out;
  out.class_names = v.class_names;
  out.positions.reserve(total);
  const bool colors = v.has_colors();
  const bool labels = !mesh.triangle_labels.empty() || v.has_labels();
  const bool instances = !mesh.triangle_instances.empty() || v.has_instances();
  if (colors) out.colors.reserve(total);
  if (labels) out.labels.reserve(total);
  if (instances) out.instances.reserve(total);
  for (size_t t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f& a = v.positions[tri[0]];
    const Eigen::Vector3f& b = v.positions[tri[1]];
    const Eigen::Vector3f& c = v.positions[tri[2]];
    for (uint32_t k = 0; k < counts[t]; ++k) {
      // Uniform point in a triangle: fold the unit square onto it.
      double r1 = rng.Uniform(), r2 = rng.Uniform();
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      const float w1 = static_cast<float>(r1), w2 = static_cast<float>(r2), w0 = 1.0f - w1 - w2;
      out.positions.push_back(w0 * a + w1 * b + w2 * c);
      const int nearest = (w0 >= w1 && w0 >= w2) ? 0 : (w1 >= w2 ? 1 : 2);
      if (colors) {
        const Rgb8 &ca = v.colors[tri[0]], &cb = v.colors[tri[1]], &cc = v.colors[tri[2]];
        auto mix = [&](uint8_t x, uint8_t y, uint8_t z) {
          return static_cast<uint8_t>(std::lround(w0 * x + w1 * y + w2 * z));
        };
        out.colors.push_back({mix(ca.r, cb.r, cc.r), mix(ca.g, cb.g, cc.g), mix(ca.b, cb.b, cc.b)});
      }
      if (labels) {
        out.labels.push_back(!mesh.triangle_labels.empty() ? mesh.triangle_labels[t] : v.labels[tri[nearest]]);
      }
      if (instances) {
        out.instances.push_back(!mesh.triangle_instances.empty() ? mesh.triangle_instances[t]
                                                                 : v.instances[tri[nearest]]);
      }
    }
  }
  return out;
}

}  // namespace openplace
