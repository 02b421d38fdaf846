#include "openplace/segment/maps.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "openplace/segment/components.h"
#include "openplace/util/error.h"
#include "openplace/util/memory.h"
#include "openplace/util/random.h"

namespace openplace {

void MapOptions::Check() const {
  Require(footprint_max_hole_m2 >= 0, "footprint hole limit must be >= 0 m^2");
  Require(std::isfinite(cell_m) && cell_m >= 0.005 && cell_m <= 2.0,
          "cell size must be between 0.005 and 2 m (got " + std::to_string(cell_m) + ")");
  Require(margin_m >= 0 && margin_m < 100, "grid margin must be in [0, 100) m");
  Require(std::isfinite(occupancy_points_per_m2) && occupancy_points_per_m2 >= 0,
          "occupancy density must be a finite number of points per m^2 >= 0 (0: every point)");
  Require(slices >= 1 && slices <= 1000, "slice count must be 1 to 1000");
  Require(delta_b > delta_t && delta_t > 1, "slice thresholds need delta_b > delta_t > 1");
  Require(border_vote > 0 && border_vote <= 1, "border vote must be in (0, 1]");
  Require(gamma >= 0 && gamma <= 1, "gamma must be in [0, 1]");
  Require(density_percentile > 0 && density_percentile <= 1, "density percentile must be in (0, 1]");
}

Grid<uint8_t> FillHoles(const Grid<uint8_t>& mask, size_t max_hole_cells) {
  // The background's 4-connected pieces: those that touch the grid's edge are
  // outside, the others are holes, filled unless larger than the limit.
  const GridSpec& spec = mask.spec;
  int count = 0;
  const LabelGrid pieces = LabelComponents(
      spec, Connectivity::kFour, [&](int x, int y) { return mask.at(x, y) == 0; }, &count);
  std::vector<size_t> cells(size_t(count) + 1, 0);
  std::vector<uint8_t> outside(size_t(count) + 1, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const int32_t piece = pieces.at(x, y);
      ++cells[size_t(piece)];
      if (x == 0 || y == 0 || x == spec.width - 1 || y == spec.height - 1) outside[size_t(piece)] = 1;
    }
  }
  Grid<uint8_t> out(spec, 0);
  for (size_t i = 0; i < out.size(); ++i) {
    const size_t piece = size_t(pieces.data[i]);
    out.data[i] = piece == 0 || (!outside[piece] && cells[piece] <= max_hole_cells) ? 1 : 0;
  }
  return out;
}

namespace {
// One pass of the separable filter along `lines` lines of `length` cells:
// out(i) is whether any (dilate) or no (erode) cell within r of i is `hit`,
// with running counts. Outside the grid counts as background.
template <typename In, typename Out>
void SquareFilterPass(int lines, int length, int r, bool dilate, In in, Out out) {
  const uint8_t hit = dilate ? 1 : 0;
  for (int line = 0; line < lines; ++line) {
    int count = 0;  // cells equal to `hit` in the window
    for (int i = -r; i < length; ++i) {
      const int add = i + r, drop = i - r - 1;
      if (add < length && in(line, add) == hit) ++count;
      if (drop >= 0 && in(line, drop) == hit) --count;
      if (i >= 0) {
        const bool edge = !dilate && (i - r < 0 || i + r >= length);
        out(line, i) = dilate ? (count > 0) : (count == 0 && !edge);
      }
    }
  }
}

// Separable square (Chebyshev) max filter with running counts: O(cells).
Grid<uint8_t> SquareFilter(const Grid<uint8_t>& mask, int r, bool dilate) {
  if (r <= 0) return mask;
  const int w = mask.width(), h = mask.height();
  Grid<uint8_t> tmp(mask.spec, 0), out(mask.spec, 0);
  SquareFilterPass(
      h, w, r, dilate, [&](int y, int x) { return mask.at(x, y); },
      [&](int y, int x) -> uint8_t& { return tmp.at(x, y); });
  SquareFilterPass(
      w, h, r, dilate, [&](int x, int y) { return tmp.at(x, y); },
      [&](int x, int y) -> uint8_t& { return out.at(x, y); });
  return out;
}
}  // namespace

double WallPointDensity(const Grid<uint32_t>& band_counts, double band_height_m) {
  // The point-weighted median count: half of the band's points lie in cells
  // with at least this many. Wall cells dominate it (they hold a wall's
  // full height); stray points and thin clutter do not move it.
  std::vector<uint32_t> nonzero;
  uint64_t total = 0;
  for (uint32_t v : band_counts.data) {
    if (v == 0) continue;
    nonzero.push_back(v);
    total += v;
  }
  if (nonzero.empty() || band_height_m <= 0) return 0;
  std::sort(nonzero.begin(), nonzero.end());
  uint64_t below = 0;
  uint32_t median = nonzero.back();
  for (uint32_t v : nonzero) {
    below += v;
    if (2 * below >= total) {
      median = v;
      break;
    }
  }
  return median / (band_counts.spec.cell_m * band_height_m);
}

Grid<uint8_t> Dilate(const Grid<uint8_t>& mask, int r) { return SquareFilter(mask, r, true); }
Grid<uint8_t> Erode(const Grid<uint8_t>& mask, int r) { return SquareFilter(mask, r, false); }

namespace {

// The floor's grid: its points' bounds plus the margin, refused when too
// large per side or for the memory budget.
GridSpec FloorGridSpec(const PointCloud& cloud, const FloorBand& floor, const MapOptions& options) {
  // Bounds of the floor's points.
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  size_t n = 0;
  for (const Eigen::Vector3f& p : cloud.positions) {
    if (p.z() < floor.z_min || p.z() >= floor.z_max) continue;
    min_x = std::min<double>(min_x, p.x());
    max_x = std::max<double>(max_x, p.x());
    min_y = std::min<double>(min_y, p.y());
    max_y = std::max<double>(max_y, p.y());
    ++n;
  }
  Require(n > 0, "floor " + std::to_string(floor.index) + " has no points");
  GridSpec spec;
  spec.cell_m = options.cell_m;
  spec.origin_x = std::floor((min_x - options.margin_m) / options.cell_m) * options.cell_m;
  spec.origin_y = std::floor((min_y - options.margin_m) / options.cell_m) * options.cell_m;
  const double w = std::ceil((max_x + options.margin_m - spec.origin_x) / options.cell_m);
  const double h = std::ceil((max_y + options.margin_m - spec.origin_y) / options.cell_m);
  if (w > static_cast<double>(options.max_cells_per_side) || h > static_cast<double>(options.max_cells_per_side)) {
    throw Error("floor " + std::to_string(floor.index) + " needs a grid of " +
                std::to_string(static_cast<long long>(w)) + " x " + std::to_string(static_cast<long long>(h)) +
                " cells at " + std::to_string(options.cell_m) + " m, more than " +
                std::to_string(options.max_cells_per_side) + " per side; use a larger cell size (maps.cell_m)");
  }
  spec.width = std::max(1, static_cast<int>(w));
  spec.height = std::max(1, static_cast<int>(h));
  // The maps, the slice bits (twice) and the detector's grids per cell.
  CheckMemoryBudget(spec.size() * (48 + 16 * static_cast<uint64_t>((options.slices + 63) / 64)),
                    "the maps of floor " + std::to_string(floor.index) + " (" + std::to_string(spec.width) + " x " +
                        std::to_string(spec.height) + " cells at " + std::to_string(options.cell_m) + " m)");
  return spec;
}

// G_den: counts normalised by a high percentile of the non-empty cells, so
// that a few very dense cells do not flatten the map.
Grid<float> NormalisedDensity(const Grid<uint32_t>& counts, double percentile) {
  std::vector<uint32_t> nonzero;
  nonzero.reserve(counts.size() / 4);
  for (uint32_t v : counts.data) {
    if (v > 0) nonzero.push_back(v);
  }
  double scale = 1;
  if (!nonzero.empty()) {
    const size_t k = std::min(nonzero.size() - 1, static_cast<size_t>(percentile * (nonzero.size() - 1)));
    std::nth_element(nonzero.begin(), nonzero.begin() + static_cast<std::ptrdiff_t>(k), nonzero.end());
    scale = std::max<uint32_t>(1, nonzero[k]);
  }
  Grid<float> density(counts.spec, 0.0f);
  for (size_t c = 0; c < counts.size(); ++c)
    density.data[c] = std::min(1.0f, static_cast<float>(counts.data[c] / scale));
  return density;
}

// A slice's occupancy counts within r cells of a cell: a scanned wall is two
// sparse lines of points, and at this tolerance it covers its thickness in
// every slice.
std::vector<uint64_t> DilateSlices(const GridSpec& spec, const std::vector<uint64_t>& slice_bits, int words, int r) {
  if (r <= 0) return slice_bits;
  std::vector<uint64_t> near_bits(slice_bits.size(), 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const size_t c = static_cast<size_t>(y) * spec.width + x;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          if (!spec.Contains(x + dx, y + dy)) continue;
          const size_t n = static_cast<size_t>(y + dy) * spec.width + (x + dx);
          for (int wd = 0; wd < words; ++wd) near_bits[c * words + wd] |= slice_bits[n * words + wd];
        }
      }
    }
  }
  return near_bits;
}

// The slices and the height of slice k's centre above the floor.
struct SliceLayout {
  int slices = 0, words = 0;
  double lo = 0, slice_h = 0;
  double Centre(int k) const { return lo + (k + 0.5) * slice_h; }
};

// Lintels: occupied in a slice above door height, empty in every slice at
// body height (raw occupancy, so that a door's opening stays open).
Grid<uint8_t> LintelMap(const GridSpec& spec, const std::vector<uint64_t>& slice_bits, const SliceLayout& sl,
                        const FloorBand& floor, const MapOptions& options) {
  Grid<uint8_t> lintel(spec, 0);
  uint64_t upper[16] = {}, body[16] = {};
  bool any_upper = false;
  for (int k = 0; k < sl.slices; ++k) {
    const double zc = sl.Centre(k) - floor.z_floor;
    if (zc > options.door_top_m) upper[k / 64] |= uint64_t{1} << (k % 64), any_upper = true;
    if (zc >= options.body_low_m && zc <= options.body_high_m) body[k / 64] |= uint64_t{1} << (k % 64);
  }
  if (!any_upper) return lintel;
  for (size_t c = 0; c < spec.size(); ++c) {
    bool up = false, mid = false;
    for (int wd = 0; wd < sl.words; ++wd) {
      up |= (slice_bits[c * sl.words + wd] & upper[wd]) != 0;
      mid |= (slice_bits[c * sl.words + wd] & body[wd]) != 0;
    }
    lintel.data[c] = up && !mid;
  }
  // A lintel face is a line of cells; stray points above door height
  // (mixed pixels, noise) are isolated: keep cells with two neighbours.
  Grid<uint8_t> kept(spec, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (!lintel.at(x, y)) continue;
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if ((dx || dy) && spec.Contains(x + dx, y + dy)) n += lintel.at(x + dx, y + dy);
      kept.at(x, y) = n >= 2;
    }
  }
  return kept;
}

// Structure just below the ceiling (dilated occupancy, like the border map).
Grid<uint8_t> NearCeilingMap(const GridSpec& spec, const std::vector<uint64_t>& near_bits, const SliceLayout& sl,
                             const FloorBand& floor, const MapOptions& options) {
  Grid<uint8_t> near_ceiling(spec, 0);
  uint64_t top[16] = {};
  bool any = false;
  for (int k = 0; k < sl.slices; ++k) {
    if (sl.Centre(k) > floor.z_ceiling - options.ceiling_band_m) top[k / 64] |= uint64_t{1} << (k % 64), any = true;
  }
  if (!any) top[(sl.slices - 1) / 64] |= uint64_t{1} << ((sl.slices - 1) % 64);
  for (size_t c = 0; c < spec.size(); ++c) {
    bool hit = false;
    for (int wd = 0; wd < sl.words; ++wd) hit |= (near_bits[c * sl.words + wd] & top[wd]) != 0;
    near_ceiling.data[c] = hit;
  }
  return near_ceiling;
}

// Eq. (1): S_k, the occupied area of slice k, against S, the footprint area;
// slices with S / delta_b < S_k < S / delta_t are kept. A floor with walls
// has wall-like slices; when clutter or an unusual storey puts every S_k
// outside the range, the quarter of the slices nearest to it (in log area)
// are kept instead, so that the border map is not left empty.
void KeepWallLikeSlices(FloorMaps& maps, const std::vector<uint64_t>& near_bits, const SliceLayout& sl,
                        const MapOptions& options) {
  const GridSpec& spec = maps.spec;
  const int slices = sl.slices;
  std::vector<size_t> occupied(slices, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    for (int k = 0; k < slices; ++k) occupied[k] += (near_bits[c * sl.words + k / 64] >> (k % 64)) & 1;
  }
  const double s_total = maps.footprint_area_m2;
  const double s_low = s_total / options.delta_b, s_high = s_total / options.delta_t;
  for (int k = 0; k < slices; ++k) {
    const double s_k = static_cast<double>(occupied[k]) * spec.CellArea();
    maps.slice_area_m2.push_back(s_k);
    maps.slice_kept.push_back(s_k > s_low && s_k < s_high);
  }
  if (std::any_of(maps.slice_kept.begin(), maps.slice_kept.end(), [](bool b) { return b; })) return;
  std::vector<std::pair<double, int>> distance;
  for (int k = 0; k < slices; ++k) {
    const double s_k = maps.slice_area_m2[k];
    if (s_k <= 0 || s_total <= 0) continue;
    distance.emplace_back(s_k >= s_high ? std::log(s_k / s_high) : std::log(s_low / s_k), k);
  }
  std::sort(distance.begin(), distance.end());
  const size_t n = std::min(distance.size(), static_cast<size_t>(std::max(1, (slices + 3) / 4)));
  for (size_t i = 0; i < n; ++i) maps.slice_kept[distance[i].second] = true;
  maps.slices_nearest_kept = static_cast<int>(n);
}

// Eq. (2): a cell is border when occupied in at least border_vote of the
// kept slices (maps.slice_kept); also counts the kept slices and the votes.
void BorderMap(FloorMaps& maps, const std::vector<uint64_t>& near_bits, int words, const MapOptions& options) {
  const GridSpec& spec = maps.spec;
  uint64_t kept_mask[16] = {};
  for (int k = 0; k < options.slices; ++k) {
    if (!maps.slice_kept[k]) continue;
    ++maps.slices_kept;
    kept_mask[k / 64] |= uint64_t{1} << (k % 64);
  }
  maps.border = Grid<uint8_t>(spec, 0);
  maps.kept_votes = Grid<uint8_t>(spec, 0);
  if (maps.slices_kept == 0) return;
  const int need = std::max(1, static_cast<int>(std::ceil(options.border_vote * maps.slices_kept - 1e-9)));
  for (size_t c = 0; c < spec.size(); ++c) {
    int votes = 0;
    for (int wd = 0; wd < words; ++wd) votes += __builtin_popcountll(near_bits[c * words + wd] & kept_mask[wd]);
    maps.border.data[c] = votes >= need;
    maps.kept_votes.data[c] = static_cast<uint8_t>(std::min(votes, 255));
  }
}

// Eq. (3): G_combine = gamma * G_den + (1 - gamma) * G_border.
Grid<float> CombinedMap(const Grid<float>& density, const Grid<uint8_t>& border, double gamma) {
  Grid<float> combined(density.spec, 0.0f);
  for (size_t c = 0; c < combined.size(); ++c) {
    combined.data[c] = static_cast<float>(gamma * density.data[c] + (1 - gamma) * border.data[c]);
  }
  return combined;
}

}  // namespace

FloorMaps ComputeFloorMaps(const PointCloud& cloud, const FloorBand& floor, const MapOptions& options) {
  options.Check();
  FloorMaps maps;
  maps.floor_index = floor.index;
  maps.spec = FloorGridSpec(cloud, floor, options);
  const GridSpec& spec = maps.spec;

  const double lo = floor.z_floor + options.band_clearance_m;
  const double hi = std::max(lo + 0.1, floor.z_ceiling - options.band_clearance_m);
  const int slices = options.slices;
  const double slice_h = (hi - lo) / slices;
  Grid<uint32_t> counts(spec, 0);
  // Pass 1: the points of the band per cell (G_den's counts).
  for (const Eigen::Vector3f& p : cloud.positions) {
    if (p.z() < lo || p.z() >= hi || p.z() < floor.z_min || p.z() >= floor.z_max) continue;
    const int x = spec.CellX(p.x()), y = spec.CellY(p.y());
    if (spec.Contains(x, y)) ++counts.data[static_cast<size_t>(y) * spec.width + x];
  }
  // Occupancy (footprint, floor, slices) is binary, so it grows with the scan's
  // density: a denser scan puts a point in more of the cells beside a wall's
  // faces and in more stray cells, until every slice's S_k exceeds S /
  // delta_t. The binary maps are therefore computed from the points thinned
  // to a fixed density on walls, estimated from the floor's own counts.
  maps.wall_points_per_m2 = WallPointDensity(counts, hi - lo);
  maps.occupancy_keep = 1.0;
  if (options.occupancy_points_per_m2 > 0 && maps.wall_points_per_m2 > options.occupancy_points_per_m2) {
    maps.occupancy_keep = options.occupancy_points_per_m2 / maps.wall_points_per_m2;
  }
  // A point is kept when a hash of its index falls below the share: the same
  // file gives the same maps, whatever the thread count.
  const uint64_t keep_below =
      maps.occupancy_keep >= 1.0 ? UINT64_MAX : static_cast<uint64_t>(std::ldexp(maps.occupancy_keep, 64));
  Grid<uint8_t> any(spec, 0);
  maps.floor_seen = Grid<uint8_t>(spec, 0);
  const bool underside = floor.index > 0;
  if (underside) maps.underside_seen = Grid<uint8_t>(spec, 0);
  const double underside_lo = floor.z_floor - kUndersideDepthM, underside_hi = floor.z_floor - options.band_clearance_m;
  // One bit per slice per cell (up to 64 slices packed, more in chunks).
  const int words = (slices + 63) / 64;
  std::vector<uint64_t> slice_bits(spec.size() * words, 0);
  for (size_t i = 0; i < cloud.positions.size(); ++i) {
    const Eigen::Vector3f& p = cloud.positions[i];
    if (underside && p.z() >= underside_lo && p.z() < underside_hi) {
      const int x = spec.CellX(p.x()), y = spec.CellY(p.y());
      if (spec.Contains(x, y)) maps.underside_seen.at(x, y) = 1;
    }
    if (p.z() < floor.z_min || p.z() >= floor.z_max) continue;
    if (keep_below != UINT64_MAX) {
      uint64_t state = i;
      if (SplitMix64(state) >= keep_below) continue;
    }
    const int x = spec.CellX(p.x()), y = spec.CellY(p.y());
    if (!spec.Contains(x, y)) continue;
    const size_t c = static_cast<size_t>(y) * spec.width + x;
    any.data[c] = 1;
    if (std::abs(p.z() - floor.z_floor) < options.band_clearance_m) maps.floor_seen.data[c] = 1;
    if (p.z() < lo || p.z() >= hi) continue;
    const int k = std::min(slices - 1, static_cast<int>((p.z() - lo) / slice_h));
    slice_bits[c * words + k / 64] |= uint64_t{1} << (k % 64);
  }
  // Footprint: everything under the floor's points, small gaps of sparse
  // sampling closed, enclosed holes filled.
  const int close_r = std::max(1, static_cast<int>(std::lround(0.15 / options.cell_m)));
  maps.footprint = FillHoles(Erode(Dilate(any, close_r), close_r),
                             static_cast<size_t>(options.footprint_max_hole_m2 / spec.CellArea()));
  size_t footprint_cells = 0;
  for (uint8_t v : maps.footprint.data) footprint_cells += v;
  maps.footprint_area_m2 = static_cast<double>(footprint_cells) * spec.CellArea();

  maps.density = NormalisedDensity(counts, options.density_percentile);

  const SliceLayout sl{slices, words, lo, slice_h};
  const std::vector<uint64_t> near_bits = DilateSlices(spec, slice_bits, words, options.slice_dilation_cells);
  maps.lintel = LintelMap(spec, slice_bits, sl, floor, options);
  maps.near_ceiling = NearCeilingMap(spec, near_bits, sl, floor, options);
  slice_bits.clear();
  slice_bits.shrink_to_fit();
  KeepWallLikeSlices(maps, near_bits, sl, options);
  BorderMap(maps, near_bits, words, options);
  maps.combined = CombinedMap(maps.density, maps.border, options.gamma);
  return maps;
}

}  // namespace openplace
