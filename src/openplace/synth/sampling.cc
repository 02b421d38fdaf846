#include "openplace/synth/sampling.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "openplace/util/error.h"
#include "openplace/util/parallel.h"
#include "openplace/util/random.h"

namespace openplace::synth {

void SamplingOptions::Check() const {
  Require(std::isfinite(density_per_m2) && density_per_m2 > 0 && density_per_m2 <= 1e6,
          "density must be in (0, 1e6] points per m^2");
  Require(target_points <= 200'000'000, "at most 200 million points");
  Require(noise_m >= 0 && noise_m <= 0.2, "noise must be in [0, 0.2] m");
  Require(outlier_fraction >= 0 && outlier_fraction <= 0.1, "outlier fraction must be in [0, 0.1]");
  Require(station_area_m2 > 1, "station area must exceed 1 m^2");
  Require(max_stations_per_room >= 1 && max_stations_per_room <= 64, "stations per room must be 1 to 64");
  Require(scanner_min_height_m > 0.2 && scanner_max_height_m >= scanner_min_height_m, "invalid scanner height range");
  Require(max_range_m > 1, "scanner range must exceed 1 m");
}

namespace {

Rgb8 Shade(Rgb8 c, float cosine, Rng& rng) {
  const float f = 0.62f + 0.38f * std::abs(cosine);
  auto ch = [&](uint8_t v) {
    return static_cast<uint8_t>(std::clamp(static_cast<int>(std::lround(v * f)) + rng.Int(-5, 5), 0, 255));
  };
  return {ch(c.r), ch(c.g), ch(c.b)};
}

Eigen::Vector3f Jitter(const Eigen::Vector3f& p, double sigma, Rng& rng) {
  if (sigma <= 0) return p;
  return p + Eigen::Vector3f(static_cast<float>(rng.Normal(0, sigma)), static_cast<float>(rng.Normal(0, sigma)),
                             static_cast<float>(rng.Normal(0, sigma)));
}

struct Face {
  // A rectangle in the solid's local frame: origin + a * e1 + b * e2, a, b in [0, 1].
  Eigen::Vector3f origin, e1, e2, normal;
  float area;
};

std::vector<Face> BoxFaces(const Solid& s) {
  std::vector<Face> faces;
  const Eigen::Vector3f h = s.half;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      if (axis == 2 && sign > 0 && !s.sample_top) continue;
      if (axis == 2 && sign < 0 && !s.sample_bottom) continue;
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      Face f;
      f.normal = Eigen::Vector3f::Zero();
      f.normal[axis] = static_cast<float>(sign);
      f.origin = -h;
      f.origin[axis] = sign * h[axis];
      f.e1 = Eigen::Vector3f::Zero();
      f.e1[a1] = 2 * h[a1];
      f.e2 = Eigen::Vector3f::Zero();
      f.e2[a2] = 2 * h[a2];
      f.area = f.e1.norm() * f.e2.norm();
      faces.push_back(f);
    }
  }
  return faces;
}

double SolidArea(const Solid& s, const std::vector<Polygon2>& polys) {
  switch (s.shape) {
    case Solid::Shape::kBox: {
      double a = 0;
      for (const Face& f : BoxFaces(s)) a += f.area;
      return a;
    }
    case Solid::Shape::kCylinder: {
      const double r = s.half.x(), h = 2 * s.half.z();
      return 2 * M_PI * r * h + (s.sample_top ? M_PI * r * r : 0) + (s.sample_bottom ? M_PI * r * r : 0);
    }
    case Solid::Shape::kSlab:
      return Area(polys[s.slab_polygon]) * ((s.sample_top ? 1 : 0) + (s.sample_bottom ? 1 : 0));
  }
  return 0;
}

uint64_t CountFor(double area, double density, Rng& rng) {
  return static_cast<uint64_t>(std::floor(area * density + rng.Uniform()));
}

// Uniform surface samples of one solid; points inside other solids dropped.
void SampleSolid(const FloorScene& fs, int index, double density, double noise, Rng& rng, PointCloud& out) {
  const Solid& s = fs.solids[index];
  auto emit = [&](const Eigen::Vector3f& p_world, const Eigen::Vector3f& n_world) {
    if (fs.InsideAnySolid(p_world, 0.002f, index)) return;
    out.positions.push_back(Jitter(p_world, noise, rng));
    out.colors.push_back(Shade(s.color, n_world.z() * 0.6f + 0.4f, rng));
    out.labels.push_back(s.label);
    out.instances.push_back(s.instance);
  };
  switch (s.shape) {
    case Solid::Shape::kBox:
      for (const Face& f : BoxFaces(s)) {
        const uint64_t n = CountFor(f.area, density, rng);
        const Eigen::Vector3f nw = s.ToWorldDirection(f.normal);
        for (uint64_t k = 0; k < n; ++k) {
          const Eigen::Vector3f l =
              f.origin + static_cast<float>(rng.Uniform()) * f.e1 + static_cast<float>(rng.Uniform()) * f.e2;
          emit(s.center + s.ToWorldDirection(l), nw);
        }
      }
      break;
    case Solid::Shape::kCylinder: {
      const float r = s.half.x(), hz = s.half.z();
      const uint64_t side = CountFor(2 * M_PI * r * 2 * hz, density, rng);
      for (uint64_t k = 0; k < side; ++k) {
        const double a = rng.Uniform(0, 2 * M_PI);
        const Eigen::Vector3f n(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
        const Eigen::Vector3f l(r * n.x(), r * n.y(), static_cast<float>(rng.Uniform(-hz, hz)));
        emit(s.center + s.ToWorldDirection(l), s.ToWorldDirection(n));
      }
      for (int sign : {-1, 1}) {
        if ((sign > 0 && !s.sample_top) || (sign < 0 && !s.sample_bottom)) continue;
        const uint64_t cap = CountFor(M_PI * r * r, density, rng);
        for (uint64_t k = 0; k < cap; ++k) {
          const double rr = r * std::sqrt(rng.Uniform()), a = rng.Uniform(0, 2 * M_PI);
          const Eigen::Vector3f l(static_cast<float>(rr * std::cos(a)), static_cast<float>(rr * std::sin(a)),
                                  sign * hz);
          emit(s.center + s.ToWorldDirection(l), Eigen::Vector3f(0, 0, static_cast<float>(sign)));
        }
      }
      break;
    }
    case Solid::Shape::kSlab: {
      const Polygon2& poly = fs.slab_polygons[s.slab_polygon];
      const Box2 b = Bounds(poly);
      for (int sign : {-1, 1}) {
        if ((sign > 0 && !s.sample_top) || (sign < 0 && !s.sample_bottom)) continue;
        const uint64_t n = CountFor(Area(poly), density, rng);
        const float z = s.center.z() + sign * s.half.z();
        for (uint64_t k = 0; k < n;) {  // rejection sampling in the bounding box
          const Vec2 q(rng.Uniform(b.min.x(), b.max.x()), rng.Uniform(b.min.y(), b.max.y()));
          if (!PointInPolygon(poly, q)) continue;
          ++k;
          emit(Eigen::Vector3f(static_cast<float>(q.x()), static_cast<float>(q.y()), z),
               Eigen::Vector3f(0, 0, static_cast<float>(sign)));
        }
      }
      break;
    }
  }
}

struct Station {
  int floor = 0;  // index into scene.floors
  Eigen::Vector3f position;
};

std::vector<Station> PlaceStations(const Scene& scene, const BuildingLayout& layout, const SamplingOptions& options,
                                   uint64_t seed) {
  std::vector<Station> stations;
  for (size_t fi = 0; fi < scene.floors.size(); ++fi) {
    const FloorScene& fs = scene.floors[fi];
    for (const RoomInfo& room : layout.rooms) {
      if (room.floor != fs.floor_index) continue;
      Rng rng(DeriveSeed(seed, 0x57A7u + static_cast<uint64_t>(room.id)));
      const double area = Area(room.polygon);
      const int count =
          std::clamp(static_cast<int>(std::lround(area / options.station_area_m2)), 1, options.max_stations_per_room);
      const Box2 box = Bounds(room.polygon);
      int placed = 0;
      // Relax the clearances step by step so that tiny rooms still get a station.
      for (double wall_margin : {0.5, 0.35, 0.2}) {
        for (int attempt = 0; attempt < 300 && placed < count; ++attempt) {
          const Vec2 q(rng.Uniform(box.min.x(), box.max.x()), rng.Uniform(box.min.y(), box.max.y()));
          if (!PointInPolygon(room.polygon, q) || DistanceToBoundary(room.polygon, q) < wall_margin) continue;
          const float z =
              static_cast<float>(fs.z_floor + rng.Uniform(options.scanner_min_height_m, options.scanner_max_height_m));
          const Eigen::Vector3f p(static_cast<float>(q.x()), static_cast<float>(q.y()),
                                  std::min(z, static_cast<float>(fs.z_ceiling - 0.2)));
          // Not inside or right above furniture: clear vertical line to the floor.
          bool blocked = false;
          for (float dz = 0.05f; p.z() - dz > fs.z_floor + 0.3f && !blocked; dz += 0.1f) {
            blocked = fs.InsideAnySolid(p - Eigen::Vector3f(0, 0, dz), -0.15f, -1);
          }
          if (blocked) continue;
          stations.push_back({static_cast<int>(fi), p});
          ++placed;
        }
        if (placed > 0) break;
      }
    }
  }
  return stations;
}

// Casts a stratified spherical pattern of about `rays` rays from a station.
void ScanStation(const FloorScene& fs, const Station& st, uint64_t rays, const SamplingOptions& options, Rng& rng,
                 std::vector<uint32_t>& stamp, PointCloud& out) {
  const double el_min = -75.0 * M_PI / 180, el_max = 89.0 * M_PI / 180;
  const uint64_t rows = std::max<uint64_t>(2, static_cast<uint64_t>(std::sqrt(rays / 2.0)));
  const uint64_t cols = std::max<uint64_t>(4, rays / rows);
  const double d_el = (el_max - el_min) / rows, d_az = 2 * M_PI / cols;
  const double az0 = rng.Uniform(0, 2 * M_PI);
  uint32_t ray_id = 0;
  std::fill(stamp.begin(), stamp.end(), 0);
  for (uint64_t r = 0; r < rows; ++r) {
    for (uint64_t c = 0; c < cols; ++c) {
      const double el = el_min + (r + rng.Uniform()) * d_el;
      const double az = az0 + (c + rng.Uniform()) * d_az;
      const Eigen::Vector3f dir(static_cast<float>(std::cos(el) * std::cos(az)),
                                static_cast<float>(std::cos(el) * std::sin(az)), static_cast<float>(std::sin(el)));
      const auto hit = fs.Cast(st.position, dir, static_cast<float>(options.max_range_m), stamp, ray_id);
      if (!hit) continue;
      const Solid& s = fs.solids[hit->solid];
      if (options.outlier_fraction > 0 && rng.Bernoulli(options.outlier_fraction)) {
        // A mixed pixel: a ghost point in front of the surface.
        out.positions.push_back(st.position + dir * (hit->t * static_cast<float>(rng.Uniform(0.3, 0.95))));
        out.colors.push_back({128, 128, 128});
        out.labels.push_back(0);
        out.instances.push_back(0);
        continue;
      }
      out.positions.push_back(Jitter(st.position + dir * hit->t, options.noise_m, rng));
      out.colors.push_back(Shade(s.color, hit->normal.dot(dir), rng));
      out.labels.push_back(s.label);
      out.instances.push_back(s.instance);
    }
  }
}

// Keeps exactly `target` points, spread evenly over the cloud (selection
// sampling, order preserved).
void SubsampleTo(PointCloud& cloud, uint64_t target, Rng& rng) {
  if (cloud.size() <= target) return;
  std::vector<bool> keep(cloud.size(), false);
  uint64_t needed = target, left = cloud.size();
  for (size_t i = 0; i < cloud.size(); ++i, --left) {
    if (rng.Uniform() * static_cast<double>(left) < static_cast<double>(needed)) {
      keep[i] = true;
      --needed;
    }
  }
  cloud.Filter(keep);
}

PointCloud Concatenate(std::vector<PointCloud>& parts) {
  size_t total = 0;
  for (const PointCloud& p : parts) total += p.size();
  PointCloud out;
  out.positions.reserve(total);
  out.colors.reserve(total);
  out.labels.reserve(total);
  out.instances.reserve(total);
  for (PointCloud& p : parts) {
    out.positions.insert(out.positions.end(), p.positions.begin(), p.positions.end());
    out.colors.insert(out.colors.end(), p.colors.begin(), p.colors.end());
    out.labels.insert(out.labels.end(), p.labels.begin(), p.labels.end());
    out.instances.insert(out.instances.end(), p.instances.begin(), p.instances.end());
    p = PointCloud();
  }
  return out;
}

PointCloud SampleUniform(const Scene& scene, double density, const SamplingOptions& options, uint64_t seed) {
  std::vector<std::pair<int, int>> items;  // (floor, solid)
  for (size_t f = 0; f < scene.floors.size(); ++f)
    for (size_t s = 0; s < scene.floors[f].solids.size(); ++s)
      items.emplace_back(static_cast<int>(f), static_cast<int>(s));
  std::vector<PointCloud> parts(items.size());
  std::atomic<size_t> done{0};
  ParallelFor(items.size(), options.threads, [&](size_t i) {
    const auto [f, s] = items[i];
    Rng rng(DeriveSeed(seed, (static_cast<uint64_t>(f) << 32) | static_cast<uint64_t>(s)));
    SampleSolid(scene.floors[f], s, density, options.noise_m, rng, parts[i]);
    const size_t d = ++done;
    if (d % 64 == 0) ReportProgress(options.progress, "sampling surfaces", static_cast<double>(d) / items.size());
  });
  PointCloud cloud = Concatenate(parts);
  // Stray points anywhere in the building's bounds.
  Rng rng(DeriveSeed(seed, 0x07u));
  const uint64_t outliers = static_cast<uint64_t>(std::floor(cloud.size() * options.outlier_fraction));
  for (uint64_t k = 0; k < outliers; ++k) {
    cloud.positions.emplace_back(static_cast<float>(rng.Uniform(scene.min.x(), scene.max.x())),
                                 static_cast<float>(rng.Uniform(scene.min.y(), scene.max.y())),
                                 static_cast<float>(rng.Uniform(scene.min.z(), scene.max.z())));
    cloud.colors.push_back({128, 128, 128});
    cloud.labels.push_back(0);
    cloud.instances.push_back(0);
  }
  return cloud;
}

PointCloud SampleScanner(const Scene& scene, const BuildingLayout& layout, uint64_t target,
                         const SamplingOptions& options, uint64_t seed) {
  const std::vector<Station> stations = PlaceStations(scene, layout, options, seed);
  Require(!stations.empty(), "no room has space for a scanner station");
  auto scan = [&](uint64_t rays_per_station, uint64_t stream) {
    std::vector<PointCloud> parts(stations.size());
    std::atomic<size_t> done{0};
    ParallelFor(stations.size(), options.threads, [&](size_t i) {
      const Station& st = stations[i];
      const FloorScene& fs = scene.floors[st.floor];
      std::vector<uint32_t> stamp(fs.solids.size(), 0);
      Rng rng(DeriveSeed(seed, stream * 1000003u + i));
      ScanStation(fs, st, rays_per_station, options, rng, stamp, parts[i]);
      const size_t d = ++done;
      ReportProgress(options.progress, "scanning", static_cast<double>(d) / stations.size());
    });
    return parts;
  };
  // Pilot scan: the fraction of rays that hit something at each station.
  const uint64_t pilot_rays = 2000;
  std::vector<PointCloud> pilot = scan(pilot_rays, 1);
  double hits = 0;
  for (const PointCloud& p : pilot) hits += static_cast<double>(p.size()) / pilot_rays;
  hits = std::max(hits, 1e-3);
  double rays = std::ceil(static_cast<double>(target) * 1.02 / hits);
  for (int attempt = 0;; ++attempt) {
    std::vector<PointCloud> parts = scan(static_cast<uint64_t>(std::max(rays, 8.0)), 2 + attempt);
    PointCloud cloud = Concatenate(parts);
    if (cloud.size() >= target || attempt == 3) return cloud;
    rays *= 1.05 * static_cast<double>(target) / std::max<double>(cloud.size(), 1.0);
  }
}

}  // namespace

double SampleableArea(const Scene& scene) {
  double area = 0;
  for (const FloorScene& fs : scene.floors)
    for (const Solid& s : fs.solids) area += SolidArea(s, fs.slab_polygons);
  return area;
}

PointCloud SampleScene(const Scene& scene, const BuildingLayout& layout, const SamplingOptions& options,
                       uint64_t seed) {
  options.Check();
  const double area = SampleableArea(scene);
  const uint64_t target = options.target_points > 0
                              ? options.target_points
                              : static_cast<uint64_t>(std::max(1.0, area * options.density_per_m2 * 0.5));
  PointCloud cloud;
  Rng rng(DeriveSeed(seed, 0x5ABu));
  if (options.mode == SamplingMode::kUniform) {
    // Culling removes hidden faces; oversample and top up until the target is reached.
    double density = options.target_points > 0 ? 1.15 * static_cast<double>(target) / area : options.density_per_m2;
    for (int attempt = 0; attempt < 4; ++attempt) {
      cloud = SampleUniform(scene, density, options, DeriveSeed(seed, static_cast<uint64_t>(attempt)));
      if (options.target_points == 0 || cloud.size() >= target) break;
      density *= 1.1 * static_cast<double>(target) / std::max<double>(cloud.size(), 1.0);
    }
  } else {
    cloud = SampleScanner(scene, layout, target, options, seed);
  }
  if (options.target_points > 0) SubsampleTo(cloud, options.target_points, rng);
  ReportProgress(options.progress, "sampling", 1.0);
  return cloud;
}

}  // namespace openplace::synth
