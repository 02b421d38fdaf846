#include "openplace/segment/floors.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

void FloorSplitOptions::Check() const {
  Require(bin_m > 0.005 && bin_m <= 0.5, "floor split: bin must be in (0.005, 0.5] m");
  Require(area_cell_m > 0.01 && area_cell_m <= 2, "floor split: area cell must be in (0.01, 2] m");
  Require(min_storey_m > 0.5 && max_storey_m > min_storey_m, "floor split: invalid storey height range");
  Require(peak_fraction > 0 && peak_fraction < 1, "floor split: peak fraction must be in (0, 1)");
}

void ApplyRotation(PointCloud& cloud, const Eigen::Matrix3d& rotation) {
  const Eigen::Matrix3f r = rotation.cast<float>();
  for (Eigen::Vector3f& p : cloud.positions) p = r * p;
}

namespace {

// RANSAC for the largest near-horizontal plane in a subsample; returns its
// upward normal, or +z when none is found.
Eigen::Vector3d DominantHorizontalNormal(const PointCloud& cloud, const FloorSplitOptions& options) {
  Rng rng(options.seed);
  const size_t n = cloud.size();
  const size_t sample_size = std::min<size_t>(n, 60000);
  std::vector<Eigen::Vector3d> pts(sample_size);
  for (size_t i = 0; i < sample_size; ++i) pts[i] = cloud.positions[rng.Index(n)].cast<double>();
  const double cos_max = std::cos(options.max_tilt_deg * M_PI / 180.0);
  Eigen::Vector3d best_normal(0, 0, 1);
  size_t best_inliers = 0;
  // Hypotheses are scored on the first points of the sample (a random subset)
  // so that there can be many: on a two-storey scan one floor holds about a
  // tenth of the points, and three points of it come together once in about
  // a thousand draws.
  const size_t score_size = std::min<size_t>(sample_size, 8000);
  Eigen::Vector3d best_point(0, 0, 0);
  for (int iter = 0; iter < 4000 && sample_size >= 3; ++iter) {
    const Eigen::Vector3d& a = pts[rng.Index(sample_size)];
    const Eigen::Vector3d& b = pts[rng.Index(sample_size)];
    const Eigen::Vector3d& c = pts[rng.Index(sample_size)];
    Eigen::Vector3d normal = (b - a).cross(c - a);
    if (normal.norm() < 1e-9) continue;
    normal.normalize();
    if (normal.z() < 0) normal = -normal;
    if (normal.z() < cos_max) continue;
    size_t inliers = 0;
    for (size_t i = 0; i < score_size; ++i) inliers += std::abs(normal.dot(pts[i] - a)) < 0.03;
    if (inliers > best_inliers) {
      best_inliers = inliers;
      best_normal = normal;
      best_point = a;
    }
  }
  best_inliers = 0;
  for (const Eigen::Vector3d& p : pts) best_inliers += std::abs(best_normal.dot(p - best_point)) < 0.03;
  if (best_inliers < 50) return Eigen::Vector3d(0, 0, 1);
  // A tilted plane can also join the floor at one end of a long building to
  // the next storey at the other. Level only when the plane holds clearly
  // more points than the best horizontal band of the same thickness.
  {
    std::vector<double> z(sample_size);
    for (size_t i = 0; i < sample_size; ++i) z[i] = pts[i].z();
    std::sort(z.begin(), z.end());
    size_t band = 0;
    for (size_t i = 0, j = 0; i < z.size(); ++i) {
      while (z[i] - z[j] > 0.06) ++j;
      band = std::max(band, i - j + 1);
    }
    if (static_cast<double>(best_inliers) < 1.3 * static_cast<double>(band)) return Eigen::Vector3d(0, 0, 1);
  }
  // Refine by least squares on the inliers of the best plane.
  const Eigen::Vector3d seed_normal = best_normal;
  double best_offset = 0;
  {
    std::vector<double> d;
    for (const Eigen::Vector3d& p : pts) d.push_back(seed_normal.dot(p));
    // The offset with most points within 3 cm.
    std::sort(d.begin(), d.end());
    size_t best = 0;
    for (size_t i = 0, j = 0; i < d.size(); ++i) {
      while (d[i] - d[j] > 0.06) ++j;
      if (i - j + 1 > best) {
        best = i - j + 1;
        best_offset = 0.5 * (d[i] + d[j]);
      }
    }
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> inl;
  for (const Eigen::Vector3d& p : pts) {
    if (std::abs(seed_normal.dot(p) - best_offset) < 0.03) inl.push_back(p);
  }
  if (inl.size() < 50) return seed_normal;
  for (const auto& p : inl) mean += p;
  mean /= static_cast<double>(inl.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : inl) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.z() < 0) normal = -normal;
  return normal.z() >= cos_max ? normal : seed_normal;
}

struct Peak {
  double z;
  double area;
};

}  // namespace

namespace {

// Area covered in each height bin of options.bin_m: the number of distinct
// xy cells of options.area_cell_m with points in that bin, times a cell's area.
std::vector<double> AreaProfile(const PointCloud& work, const Bounds3& b, int bins, const FloorSplitOptions& options) {
  const double z0 = b.min.z();
  std::vector<std::unordered_set<uint64_t>> cells(bins);
  std::vector<double> area(bins, 0.0);
  const size_t stride = std::max<size_t>(1, work.size() / 3'000'000);  // enough points for a histogram
  for (size_t i = 0; i < work.size(); i += stride) {
    const Eigen::Vector3f& p = work.positions[i];
    const int bin = std::clamp(static_cast<int>((p.z() - z0) / options.bin_m), 0, bins - 1);
    const uint64_t cx =
        static_cast<uint32_t>(static_cast<int32_t>(std::floor((p.x() - b.min.x()) / options.area_cell_m)));
    const uint64_t cy =
        static_cast<uint32_t>(static_cast<int32_t>(std::floor((p.y() - b.min.y()) / options.area_cell_m)));
    cells[bin].insert((cx << 32) | cy);
  }
  for (int i = 0; i < bins; ++i)
    area[i] = static_cast<double>(cells[i].size()) * options.area_cell_m * options.area_cell_m;
  return area;
}

// Horizontal surfaces: local maxima of the (lightly smoothed) area profile
// above a share of the largest, each at the bin of the largest raw area nearby.
std::vector<Peak> SurfacePeaks(const std::vector<double>& area, double z0, const FloorSplitOptions& options) {
  const int bins = static_cast<int>(area.size());
  std::vector<double> smooth(bins);
  for (int i = 0; i < bins; ++i) {
    double s = 0, w = 0;
    for (int k = -1; k <= 1; ++k) {
      if (i + k < 0 || i + k >= bins) continue;
      const double wk = k == 0 ? 2 : 1;
      s += wk * area[i + k];
      w += wk;
    }
    smooth[i] = s / w;
  }
  const double max_area = *std::max_element(smooth.begin(), smooth.end());
  std::vector<Peak> peaks;
  for (int i = 0; i < bins; ++i) {
    const double left = i > 0 ? smooth[i - 1] : -1, right = i + 1 < bins ? smooth[i + 1] : -1;
    if (smooth[i] >= left && smooth[i] > right && smooth[i] >= options.peak_fraction * max_area) {
      int best = i;
      for (int k = std::max(0, i - 1); k <= std::min(bins - 1, i + 1); ++k) {
        if (area[k] > area[best]) best = k;
      }
      peaks.push_back({z0 + (best + 0.5) * options.bin_m, smooth[i]});
    }
  }
  return peaks;
}

// Walks up the surfaces: a floor, its ceiling within a storey height, the
// next floor just above; the last floor (or a cloud without storeys) runs to
// the top, z1.
void WalkUpFloors(const std::vector<Peak>& peaks, double z0, double z1, const FloorSplitOptions& options,
                  FloorSplit& split) {
  size_t i = 0;
  while (i < peaks.size()) {
    FloorBand band;
    band.index = static_cast<int>(split.floors.size());
    band.z_floor = peaks[i].z;
    // The ceiling: the lowest large surface a storey above the floor (large
    // against the largest in that window, so lintels and wardrobe tops do
    // not count, and the next floor's surface just above is not taken).
    size_t ceiling = peaks.size();
    double window_max = 0;
    for (size_t k = i + 1; k < peaks.size(); ++k) {
      const double h = peaks[k].z - band.z_floor;
      if (h >= options.min_storey_m && h <= options.max_storey_m) window_max = std::max(window_max, peaks[k].area);
    }
    for (size_t k = i + 1; k < peaks.size() && window_max > 0; ++k) {
      const double h = peaks[k].z - band.z_floor;
      if (h < options.min_storey_m) continue;
      if (h > options.max_storey_m) break;
      if (peaks[k].area >= 0.5 * window_max) {
        ceiling = k;
        break;
      }
    }
    if (ceiling == peaks.size()) {
      band.ceiling_found = false;
      break;  // the last floor: its band runs to the top
    }
    band.z_ceiling = peaks[ceiling].z;
    split.floors.push_back(band);
    // The next floor: a large surface just above this ceiling.
    size_t next = peaks.size();
    for (size_t k = ceiling + 1; k < peaks.size(); ++k) {
      if (peaks[k].z - band.z_ceiling > options.max_slab_m) break;
      if (peaks[k].area >= 0.4 * peaks[ceiling].area && (next == peaks.size() || peaks[k].area > peaks[next].area))
        next = k;
    }
    if (next == peaks.size()) {
      i = peaks.size();
      break;
    }
    i = next;
  }
  if (i < peaks.size() || split.floors.empty()) {
    // A last floor without a ceiling (or no storey structure at all).
    FloorBand band;
    band.index = static_cast<int>(split.floors.size());
    band.z_floor = i < peaks.size() ? peaks[i].z : z0;
    band.z_ceiling = z1;
    band.ceiling_found = false;
    if (band.z_ceiling - band.z_floor < 0.5 && !split.floors.empty()) {
      // Only a roof or a few stray points above the last ceiling.
    } else {
      if (split.floors.empty() && peaks.empty())
        split.notes.push_back("no horizontal surfaces found: the cloud is treated as one floor");
      else if (split.floors.empty())
        split.notes.push_back("no ceiling found: the cloud is treated as one floor");
      split.floors.push_back(band);
    }
  }
}

// Each floor owns the points from just below its floor to halfway up the slab above.
void AssignBands(double z0, double z1, FloorSplit& split) {
  for (size_t f = 0; f < split.floors.size(); ++f) {
    FloorBand& band = split.floors[f];
    band.z_min = f == 0 ? z0 - 1e-3 : 0.5 * (split.floors[f - 1].z_ceiling + band.z_floor);
    band.z_max = f + 1 < split.floors.size() ? 0.5 * (band.z_ceiling + split.floors[f + 1].z_floor) : z1 + 1e-3;
  }
}

}  // namespace

FloorSplit SplitFloors(const PointCloud& cloud, const FloorSplitOptions& options) {
  options.Check();
  Require(!cloud.empty(), "the point cloud is empty");
  FloorSplit split;
  const PointCloud* work = &cloud;
  PointCloud leveled;
  if (options.level && cloud.size() >= 100) {
    const Eigen::Vector3d normal = DominantHorizontalNormal(cloud, options);
    const double tilt = std::acos(std::clamp(normal.z(), -1.0, 1.0)) * 180.0 / M_PI;
    if (tilt > 0.2) {
      split.leveled_from_input =
          Eigen::Quaterniond::FromTwoVectors(normal, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      split.tilt_deg = tilt;
      leveled.positions = cloud.positions;
      ApplyRotation(leveled, split.leveled_from_input);
      work = &leveled;
      split.notes.push_back("the cloud was tilted by " + std::to_string(tilt).substr(0, 4) +
                            " degrees; it was leveled before segmentation");
    }
  }
  const Bounds3 b = ComputeBounds(*work);
  const double z0 = b.min.z(), z1 = b.max.z();
  const int bins = std::max(1, static_cast<int>(std::ceil((z1 - z0) / options.bin_m)) + 1);
  Require(bins < 2'000'000, "the cloud spans more than 100 km in height");
  const std::vector<Peak> peaks = SurfacePeaks(AreaProfile(*work, b, bins, options), z0, options);
  WalkUpFloors(peaks, z0, z1, options, split);
  AssignBands(z0, z1, split);
  return split;
}

}  // namespace openplace
