#include "openplace/segment/sensor_frame.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Eigenvalues>

#include "openplace/util/error.h"

namespace openplace {

void SensorFrameOptions::Check() const {
  static const char* kUp[] = {"auto", "z", "y", "x", "-z", "-y", "-x"};
  static const char* kUnits[] = {"auto", "m", "cm", "mm"};
  Require(std::find(std::begin(kUp), std::end(kUp), up) != std::end(kUp),
          "up axis must be auto, z, y, x, -z, -y or -x (got \"" + up + "\")");
  Require(std::find(std::begin(kUnits), std::end(kUnits), units) != std::end(kUnits),
          "units must be auto, m, cm or mm (got \"" + units + "\")");
  Require(sample_points >= 1000, "the frame detection needs at least 1000 sample points");
  Require(axis_advantage >= 1, "the axis advantage must be >= 1");
}

Eigen::Matrix3d SensorFrame::WorldFromInput() const {
  Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
  // Right-handed rotations that take the input's up axis to +z.
  switch (up_axis * up_sign) {
    case 2:
      r << 1, 0, 0, 0, 1, 0, 0, 0, 1;
      break;  // z
    case -2:
      r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      break;  // -z: half a turn about x
    case 1:
      r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      break;  // y: a quarter turn about x
    case -1:
      r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
      break;  // -y
    case 0:
      break;
  }
  if (up_axis == 0) {
    if (up_sign > 0) {
      r << 0, 0, -1, 0, 1, 0, 1, 0, 0;  // x: a quarter turn about y
    } else {
      r << 0, 0, 1, 0, 1, 0, -1, 0, 0;  // -x
    }
  }
  return metres_per_unit * r;
}

std::string SensorFrame::UpName() const { return std::string(up_sign < 0 ? "-" : "") + "xyz"[up_axis]; }

std::string SensorFrame::UnitsName() const {
  return metres_per_unit == 0.001 ? "mm" : metres_per_unit == 0.01 ? "cm" : "m";
}

std::string SensorFrame::Describe() const {
  const std::string unit_words = metres_per_unit == 0.001  ? "millimetres"
                                 : metres_per_unit == 0.01 ? "centimetres"
                                                           : "metres";
  std::string text = "input frame: " + UpName() + " up (" + (up_detected ? "detected" : "given") + ")";
  if (up_uncertain) text += ", another axis was nearly as likely: give the up axis to be sure";
  text += ", " + unit_words + " (";
  if (!units_detected) {
    text += "given)";
  } else if (storey_units > 0) {
    char storey[64];
    std::snprintf(storey, sizeof storey, "%.4g", storey_units);
    text += std::string("detected from a storey of ") + storey + " " + UnitsName() + ")";
  } else {
    text += "detected from the scan's height)";
  }
  return text;
}

namespace {

// Values of one axis over an even sample of the points, and their robust range.
struct AxisSample {
  std::vector<float> values;
  double lo = 0, hi = 0;  // 0.5th and 99.5th percentiles
};

std::array<AxisSample, 3> SampleAxes(const PointCloud& cloud, int sample_points) {
  std::array<AxisSample, 3> axes;
  const size_t n = cloud.size();
  const size_t stride = std::max<size_t>(1, n / static_cast<size_t>(sample_points));
  for (size_t i = 0; i < n; i += stride) {
    const Eigen::Vector3f& p = cloud.positions[i];
    if (!p.allFinite()) continue;
    for (int a = 0; a < 3; ++a) axes[a].values.push_back(p[a]);
  }
  for (AxisSample& axis : axes) {
    if (axis.values.empty()) continue;
    std::vector<float> sorted = axis.values;
    const size_t lo = sorted.size() / 200, hi = sorted.size() - 1 - sorted.size() / 200;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(lo), sorted.end());
    axis.lo = sorted[lo];
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(hi), sorted.end());
    axis.hi = sorted[hi];
  }
  return axes;
}

// Counts of the axis's values in bins of `bin` from its robust minimum.
std::vector<int> Histogram(const AxisSample& axis, double bin) {
  const int bins = std::max(1, static_cast<int>(std::ceil((axis.hi - axis.lo) / bin)) + 1);
  std::vector<int> h(static_cast<size_t>(bins), 0);
  for (float v : axis.values) {
    const double b = std::floor((v - axis.lo) / bin);
    if (b >= 0 && b < bins) ++h[static_cast<size_t>(b)];
  }
  return h;
}

// The strongest plane across an axis and the nearest other strong one
// (at least a third of its points, 10 bins away): a floor and its ceiling,
// or the floor above.
struct Planes {
  double storey = 0;  // their distance, input units (0: no second plane)
};

Planes FindPlanes(const AxisSample& axis, double bin) {
  Planes planes;
  const std::vector<int> h = Histogram(axis, bin);
  const int bins = static_cast<int>(h.size());
  auto around = [&](int i) {
    int sum = 0;
    for (int k = std::max(0, i - 1); k <= std::min(bins - 1, i + 1); ++k) sum += h[k];
    return sum;
  };
  const int p1 = static_cast<int>(std::max_element(h.begin(), h.end()) - h.begin());
  const double n = std::max<size_t>(1, axis.values.size());
  // A plane holds a clear share of the points, well over a wall's bin.
  if (around(p1) < 0.03 * n) return planes;
  int nearest = -1;
  for (int i = 0; i < bins; ++i) {
    if (std::abs(i - p1) < 10 || h[i] < h[std::max(0, i - 1)] || h[i] < h[std::min(bins - 1, i + 1)]) continue;
    if (around(i) < around(p1) / 3.0) continue;
    if (nearest < 0 || std::abs(i - p1) < std::abs(nearest - p1)) nearest = i;
  }
  if (nearest >= 0) planes.storey = std::abs(nearest - p1) * bin;
  return planes;
}

// Floors and ceilings are the largest planes: along the up axis, the two
// strongest histogram bins hold a storey's floor and ceiling, and the dense
// bins (over 5x the mean) every storey's. Their geometric mean scores an
// axis; walls split between the other two axes score less.
double PlaneScore(const AxisSample& axis, double bin) {
  const std::vector<int> h = Histogram(axis, bin);
  const int bins = static_cast<int>(h.size());
  const double n = std::max<size_t>(1, axis.values.size());
  double dense = 0;
  for (int count : h) dense += count > 5.0 * n / bins ? count / n : 0.0;
  std::vector<int> sorted = h;
  std::sort(sorted.rbegin(), sorted.rend());
  const double top2 = (sorted[0] + (sorted.size() > 1 ? sorted[1] : 0)) / n;
  return std::sqrt(top2 * dense);
}

// Sorts (key, payload) pairs by key, keys below 2^key_bits: a least
// significant digit radix sort in 11-bit digits. Written by hand because
// std::sort of the pairs was three quarters of the frame detection on
// large scans (the voxel search sorts the whole sample several times).
// `buffer` is scratch space, resized to the pairs.
void RadixSortByKey(std::vector<std::pair<uint64_t, uint32_t>>& pairs, int key_bits,
                    std::vector<std::pair<uint64_t, uint32_t>>& buffer) {
  constexpr int kDigitBits = 11;
  constexpr size_t kBuckets = size_t{1} << kDigitBits;
  buffer.resize(pairs.size());
  for (int shift = 0; shift < key_bits; shift += kDigitBits) {
    std::vector<size_t> start(kBuckets + 1, 0);
    for (const auto& p : pairs) ++start[((p.first >> shift) & (kBuckets - 1)) + 1];
    for (size_t b = 0; b < kBuckets; ++b) start[b + 1] += start[b];
    for (const auto& p : pairs) buffer[start[(p.first >> shift) & (kBuckets - 1)]++] = p;
    pairs.swap(buffer);
  }
}

// Memory that the voxel search's calls of NormalVotes share: fresh pages
// cost more than the sort on large samples.
struct VoxelScratch {
  std::vector<std::pair<uint64_t, uint32_t>> keyed, buffer;
};

// Surface normals by axis: the sample in voxels of `voxel` units; in each
// voxel with enough points that lie on a plane, the plane's normal votes
// for the axis it is within 25 degrees of. Floors, ceilings and table tops
// vote for up; walls split their votes between the two other axes. Tilts
// of a few degrees do not move the votes.
std::array<double, 3> NormalVotes(const std::array<AxisSample, 3>& axes, double voxel, double* used_share,
                                  VoxelScratch& scratch) {
  // Points grouped by voxel through a sort of their keys (faster than a
  // hash map of moments at this size); each group is used as it is found.
  // Keys count voxels from the robust minimum (lower values share the
  // first voxel) to the largest value, so that they need few bits.
  const size_t count = axes[0].values.size();
  std::array<uint64_t, 3> cells{};
  for (int a = 0; a < 3; ++a) {
    const float top = *std::max_element(axes[a].values.begin(), axes[a].values.end());
    cells[a] = static_cast<uint64_t>(std::clamp(std::floor((top - axes[a].lo) / voxel), 0.0, 2097151.0)) + 1;
  }
  std::vector<std::pair<uint64_t, uint32_t>>& keyed = scratch.keyed;
  keyed.resize(count);
  for (size_t i = 0; i < count; ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double cell = std::floor((axes[a].values[i] - axes[a].lo) / voxel);
      key = key * cells[a] + static_cast<uint64_t>(std::clamp(cell, 0.0, static_cast<double>(cells[a] - 1)));
    }
    keyed[i] = {key, static_cast<uint32_t>(i)};
  }
  int key_bits = 1;
  while (key_bits < 64 && (cells[0] * cells[1] * cells[2] - 1) >> key_bits) ++key_bits;
  RadixSortByKey(keyed, key_bits, scratch.buffer);
  std::array<double, 3> votes{0, 0, 0};
  size_t used = 0;
  for (size_t i = 0; i < count;) {
    size_t j = i;
    while (j < count && keyed[j].first == keyed[i].first) ++j;
    const size_t n = j - i;
    if (n < 6) {  // too few points for a normal
      i = j;
      continue;
    }
    used += n;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    for (size_t k = i; k < j; ++k) {
      const uint32_t p = keyed[k].second;
      const Eigen::Vector3d local(axes[0].values[p] - axes[0].lo, axes[1].values[p] - axes[1].lo,
                                  axes[2].values[p] - axes[2].lo);
      sum += local;
      outer += local * local.transpose();
    }
    i = j;
    const Eigen::Vector3d mean = sum / double(n);
    const Eigen::Matrix3d cov = outer / double(n) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    const Eigen::Vector3d values = eig.eigenvalues();              // ascending
    if (values[1] <= 0 || values[0] > 0.05 * values[1]) continue;  // not a plane
    const Eigen::Vector3d normal = eig.eigenvectors().col(0);
    for (int a = 0; a < 3; ++a) {
      if (std::abs(normal[a]) > 0.906) votes[a] += double(n);  // cos 25 degrees
    }
  }
  *used_share = static_cast<double>(used) / std::max<size_t>(1, count);
  return votes;
}

}  // namespace

SensorFrame DetectSensorFrame(const PointCloud& cloud, const SensorFrameOptions& options) {
  options.Check();
  SensorFrame frame;
  const std::array<AxisSample, 3> axes = SampleAxes(cloud, options.sample_points);
  if (axes[0].values.size() < 100) {
    // Too few points to tell: the defaults, or what was given.
    if (options.up != "auto") {
      frame.up_sign = options.up[0] == '-' ? -1 : 1;
      frame.up_axis = options.up.back() - 'x';
    }
    if (options.units == "cm") frame.metres_per_unit = 0.01;
    if (options.units == "mm") frame.metres_per_unit = 0.001;
    return frame;
  }
  // Sizes relative to the smallest extent (a storey's height for a
  // one-floor scan, whatever the unit).
  double smallest = std::numeric_limits<double>::infinity();
  for (const AxisSample& a : axes) smallest = std::min(smallest, a.hi - a.lo);
  smallest = std::max(smallest, 1e-9);

  if (options.up == "auto") {
    frame.up_detected = true;
    // Two kinds of evidence must agree before z gives way: the planes
    // (strong unless the scan is tilted, which smears them) and the normals
    // (robust to tilt, but walls outvote a floor without ceiling).
    // Voxels of about a twentieth of a storey: the spacing of the strongest
    // planes on any axis (a storey, or a room's width) when there are some.
    double scale = smallest;
    for (int a = 0; a < 3; ++a) {
      const double spacing = FindPlanes(axes[a], smallest / 100).storey;
      if (spacing > 0) scale = std::min(scale, spacing);
    }
    // A sparse scan needs larger voxels: grown until most points are in
    // voxels with enough points for a normal.
    double voxel = scale / 20, used = 0;
    VoxelScratch scratch;
    std::array<double, 3> votes = NormalVotes(axes, voxel, &used, scratch);
    while (used < 0.6 && voxel < smallest / 8) {
      voxel *= 1.5;
      votes = NormalVotes(axes, voxel, &used, scratch);
    }
    std::array<double, 3> planes;
    for (int a = 0; a < 3; ++a) planes[a] = PlaneScore(axes[a], smallest / 100);
    int best = 2;
    for (int a = 0; a < 2; ++a) {
      if (planes[a] >= options.axis_advantage * planes[2] && votes[a] > votes[2] &&
          (best == 2 || planes[a] > planes[best])) {
        best = a;
      }
    }
    frame.up_axis = best;
    for (int a = 0; a < 3; ++a) {
      if (a == best) continue;
      if (planes[a] >= planes[best] / 1.3 || votes[a] > votes[best]) frame.up_uncertain = true;
    }
  } else {
    frame.up_sign = options.up[0] == '-' ? -1 : 1;
    frame.up_axis = options.up.back() - 'x';
  }

  // Units: a storey is 1.5 to 8 m from floor to ceiling. Without a ceiling
  // the scan's height stands in for it (walls reach about a storey), and a
  // height of several storeys (up to 40 m) is accepted when no unit makes it
  // one storey. Metres win whenever they are plausible.
  const Planes up = FindPlanes(axes[frame.up_axis], smallest / 100);
  const bool has_storey = up.storey > 0;
  frame.storey_units = up.storey;
  if (options.units == "auto") {
    frame.units_detected = true;
    const double height = axes[frame.up_axis].hi - axes[frame.up_axis].lo;
    // (height in input units, the largest plausible metres), tried in order.
    std::vector<std::pair<double, double>> tries;
    if (has_storey) tries.emplace_back(frame.storey_units, 8.0);
    tries.emplace_back(height, 8.0);
    tries.emplace_back(height, 40.0);
    bool found = false;
    for (const auto& [units_high, max_m] : tries) {
      for (const double u : {1.0, 0.01, 0.001}) {
        if (!found && units_high * u >= 1.5 && units_high * u <= max_m) {
          frame.metres_per_unit = u;
          found = true;
          if (units_high != frame.storey_units) frame.storey_units = 0;
        }
      }
    }
  } else {
    frame.metres_per_unit = options.units == "cm" ? 0.01 : options.units == "mm" ? 0.001 : 1.0;
  }
  return frame;
}

nlohmann::json SensorFrameJson(const SensorFrame& frame) {
  const Eigen::Matrix3d m = frame.WorldFromInput();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return {{"up", frame.UpName()},
          {"units", frame.UnitsName()},
          {"up_detected", frame.up_detected},
          {"units_detected", frame.units_detected},
          {"world_from_input", rows}};
}

void ApplySensorFrame(PointCloud& cloud, const SensorFrame& frame) {
  if (frame.IsIdentity()) return;
  const Eigen::Matrix3f m = frame.WorldFromInput().cast<float>();
  for (Eigen::Vector3f& p : cloud.positions) p = m * p;
  cloud.offset = frame.WorldFromInput() * cloud.offset;
}

}  // namespace openplace
