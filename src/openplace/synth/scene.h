#pragma once
// The 3D scene of a building layout: walls with door and window openings,
// door and window frames, floor and ceiling slabs and furniture, as solid
// primitives (oriented boxes, vertical cylinders and horizontal polygon
// slabs) grouped per floor, with a 2D grid for ray casting.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/io/point_cloud.h"

namespace openplace::synth {

struct Solid {
  enum class Shape : uint8_t { kBox, kCylinder, kSlab };
  Shape shape = Shape::kBox;
  Eigen::Vector3f center{0, 0, 0};
  Eigen::Vector3f half{0, 0, 0};  // box: half extents in its frame; cylinder: (r, r, half height)
  float cos_yaw = 1, sin_yaw = 0;
  int slab_polygon = -1;   // slab: index into FloorScene::slab_polygons; z range from center/half
  bool sample_top = true;  // faces that can be seen (uniform sampling)
  bool sample_bottom = true;
  int32_t label = 0;
  int32_t instance = 0;
  Rgb8 color;

  // Point in the solid's frame (box and cylinder); world for slabs.
  Eigen::Vector3f ToLocal(const Eigen::Vector3f& p) const;
  Eigen::Vector3f ToWorldDirection(const Eigen::Vector3f& d) const;
};

struct Hit {
  float t = 0;
  int solid = -1;
  Eigen::Vector3f normal{0, 0, 1};  // world frame, towards the ray origin
};

// The thinnest leaf of a cavity wall; thinner walls stay solid.
inline constexpr double kMinCavityLeafM = 0.05;

struct SceneOptions {
  double interior_wall_thickness_m = 0.12;
  double exterior_wall_thickness_m = 0.25;
  bool ceiling = true;
  // Walls at least kMinCavityLeafM * 2 + this thick are two leaves with a
  // hollow of this width between them (open at the openings). 0: solid.
  double wall_cavity_m = 0.0;
  double grid_cell_m = 0.5;  // acceleration grid
  void Check() const;
};

class FloorScene {
 public:
  int floor_index = 0;
  double z_floor = 0, z_ceiling = 2.7;
  std::vector<Solid> solids;
  std::vector<Polygon2> slab_polygons;
  Eigen::Vector2d min{0, 0}, max{0, 0};  // xy bounds of all solids

  // Builds the grid; call after solids are complete.
  void Finalize(double cell_m);
  // Nearest hit along origin + t * dir with t in (t_min, t_max); dir unit.
  // `stamp` is per-thread scratch of solids.size() entries.
  std::optional<Hit> Cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_max,
                          std::vector<uint32_t>& stamp, uint32_t& ray_id) const;
  // True when p is inside some solid by more than `depth` (for uniform sampling).
  bool InsideAnySolid(const Eigen::Vector3f& p, float depth, int except) const;

 private:
  std::vector<int> CellsOf(const Solid& s) const;
  double cell_ = 0.5;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;
  std::vector<uint32_t> cell_items_;
};

struct Scene {
  std::vector<FloorScene> floors;
  std::map<int32_t, std::string> class_names;  // catalogue classes plus unknown categories
  Eigen::Vector3d min{0, 0, 0}, max{0, 0, 0};  // bounds of the whole building
};

// Geometry of every floor of the layout. Objects of categories that are not in
// the catalogue (from imported plans) are built as plain boxes and get class
// ids after the catalogue's, named by their category.
Scene BuildScene(const BuildingLayout& layout, const SceneOptions& options, uint64_t color_seed);

// Exact distance from p to the surface of the solid (for tests and checks).
float DistanceToSurface(const Solid& solid, const std::vector<Polygon2>& slab_polygons, const Eigen::Vector3f& p);

}  // namespace openplace::synth
