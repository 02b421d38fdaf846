#include "openplace/segment/region_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "openplace/segment/components.h"
#include "openplace/util/error.h"

namespace openplace {

void GeometricDetectorOptions::Check() const {
  Require(use_border || use_density, "the detector needs the border map, the density map, or both");
  Require(wall_density > 0 && wall_density <= 1, "wall density must be in (0, 1]");
  Require(door_max_width_m > 0.2 && door_max_width_m < 5, "door width must be in (0.2, 5) m");
  Require(door_contrast_m >= 0, "door contrast must be non-negative");
  Require(partial_wall_vote >= 0 && partial_wall_vote <= 1, "partial wall vote must be in [0, 1]");
  Require(min_room_area_m2 >= 0, "minimum room area must be non-negative");
  Require(min_floor_seen_share >= 0 && min_floor_seen_share <= 1, "floor-seen share must be in [0, 1]");
  Require(wall_gap_max_m >= 0 && wall_gap_max_m <= 5, "wall gap width must be in [0, 5] m");
  Require(wall_gap_min_stub_m > 0 && wall_gap_max_thickness_m > 0,
          "wall gap stub length and thickness must be positive");
  Require(wall_gap_min_side_m >= 0, "wall gap side depth must be non-negative");
  Require(wall_growth_m >= 0 && wall_growth_m <= 10, "wall growth must be in [0, 10] m");
  Require(clutter_max_area_m2 >= 0, "clutter area must be non-negative");
  Require(void_min_core_m2 >= 0 && void_clearance_m >= 0, "void core and clearance must be non-negative");
}

Grid<float> DistanceTransform(const Grid<uint8_t>& mask) {
  const int w = mask.width(), h = mask.height();
  const float inf = 1e20f;
  const float far = 1e10f;  // 'no source yet': finite, so the envelope arithmetic stays exact enough
  Grid<float> d2(mask.spec, 0.0f);
  for (size_t i = 0; i < mask.size(); ++i) d2.data[i] = mask.data[i] ? far : 0.0f;
  std::vector<float> f(std::max(w, h)), out(std::max(w, h)), z(std::max(w, h) + 2);
  std::vector<int> v(std::max(w, h));
  // 1D squared distance transform of f[0..n): the lower envelope of the
  // parabolas (q - p)^2 + f[p].
  auto pass = [&](int n) {
    int k = 0;
    v[0] = 0;
    z[0] = -inf;
    z[1] = inf;
    auto meet = [&](int q, int p) {
      return ((f[q] + static_cast<float>(q) * q) - (f[p] + static_cast<float>(p) * p)) /
             (2.0f * static_cast<float>(q - p));
    };
    for (int q = 1; q < n; ++q) {
      float s = meet(q, v[k]);
      while (k > 0 && s <= z[k]) {
        --k;
        s = meet(q, v[k]);
      }
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = inf;
    }
    k = 0;
    for (int q = 0; q < n; ++q) {
      while (z[k + 1] < static_cast<float>(q)) ++k;
      const float dq = static_cast<float>(q - v[k]);
      out[q] = dq * dq + f[v[k]];
    }
  };
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y) f[y] = d2.at(x, y);
    pass(h);
    for (int y = 0; y < h; ++y) d2.at(x, y) = out[y];
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) f[x] = d2.at(x, y);
    pass(w);
    for (int x = 0; x < w; ++x) d2.at(x, y) = out[x];
  }
  for (float& value : d2.data) value = std::sqrt(std::min(value, 1e12f));
  return d2;
}

int ConnectedComponents(const Grid<uint8_t>& mask, LabelGrid& components) {
  int count = 0;
  components = LabelComponents(
      mask.spec, Connectivity::kEight, [&](int x, int y) { return mask.at(x, y) != 0; }, &count);
  return count;
}

namespace {

// Run lengths of a (opened) free-space grid and the tests of CloseWallGaps on
// them. Counts saturate at 8 bits (the grid can be 20,000 cells a side): the
// thickness and depth limits are clamped to fit.
class GapGeometry {
 public:
  static constexpr uint8_t kFar = 254, kEdge = 255;

  GapGeometry(const Grid<uint8_t>& free, const WallGapCells& cells)
      : free_(free),
        w_(free.spec.width),
        min_stub_(std::max(1, cells.min_stub)),
        max_thickness_(std::clamp(cells.max_thickness, 1, 250)),
        min_side_(std::clamp(cells.min_side, 0, 250)) {
    const GridSpec& spec = free.spec;
    const int w = spec.width, h = spec.height;
    // Per cell and axis (0: along x, 1: along y). An obstacle cell: how many
    // obstacle cells lie between it and the free cell that ends its run on the
    // low and on the high side (kEdge when the run reaches the grid's edge). A
    // free cell: the length of its free run (in to_lo; to_hi unused).
    for (int axis = 0; axis < 2; ++axis) {
      to_lo_[axis].assign(spec.size(), kEdge);
      to_hi_[axis].assign(spec.size(), kEdge);
      const int lines = axis == 0 ? h : w, len = axis == 0 ? w : h;
      for (int line = 0; line < lines; ++line) {
        auto cell = [&](int i) {
          return axis == 0 ? static_cast<size_t>(line) * w + i : static_cast<size_t>(i) * w + line;
        };
        for (int i = 0; i < len;) {
          const bool is_free = free.data[cell(i)] != 0;
          int j = i;
          while (j + 1 < len && (free.data[cell(j + 1)] != 0) == is_free) ++j;
          for (int k = i; k <= j; ++k) {
            if (is_free) {
              to_lo_[axis][cell(k)] = static_cast<uint8_t>(std::min(j - i + 1, int{kFar}));
            } else {
              to_lo_[axis][cell(k)] = i > 0 ? static_cast<uint8_t>(std::min(k - i, int{kFar})) : kEdge;
              to_hi_[axis][cell(k)] = j + 1 < len ? static_cast<uint8_t>(std::min(j - k, int{kFar})) : kEdge;
            }
          }
          i = j + 1;
        }
      }
    }
  }

  // The free cell just past the obstacle run through (x, y) along `axis`, on
  // the low (dir -1) or high side, is free space at least min_side deep along
  // that axis: a room or a corridor, not a sliver between scan rays or noise.
  bool DeepBeyond(int axis, int x, int y, int dir) const {
    const size_t c = Index(x, y);
    const uint8_t d = dir < 0 ? to_lo_[axis][c] : to_hi_[axis][c];
    if (d == kEdge || d >= kFar) return false;
    const int step = dir * (d + 1);
    const int fx = axis == 0 ? x + step : x, fy = axis == 0 ? y : y + step;
    return to_lo_[axis][Index(fx, fy)] >= min_side_;
  }
  // Free space within max_thickness cells of obstacle cell (x, y) along `axis`, on one side at least.
  bool NearFree(int axis, int x, int y) const {
    const size_t c = Index(x, y);
    return (to_lo_[axis][c] < max_thickness_ && DeepBeyond(axis, x, y, -1)) ||
           (to_hi_[axis][c] < max_thickness_ && DeepBeyond(axis, x, y, +1));
  }
  // The obstacle run through (x, y) along `axis` is at most max_thickness long, with free space at both ends.
  bool Thin(int axis, int x, int y) const {
    const size_t c = Index(x, y);
    return to_lo_[axis][c] != kEdge && to_hi_[axis][c] != kEdge &&
           to_lo_[axis][c] + to_hi_[axis][c] + 1 <= max_thickness_ && DeepBeyond(axis, x, y, -1) &&
           DeepBeyond(axis, x, y, +1);
  }
  // A stub along `axis` ending at (x, y) and running in direction `dir` (-1 or
  // +1) away from the gap: min_stub obstacle cells, each thin across the line
  // (thin_both_sides) or with free space close on one side (an exterior wall
  // has the unknown outside on the other); a wall standing across the line has neither.
  bool Stub(int axis, int x, int y, int dir, bool thin_both_sides) const {
    for (int k = 0; k < min_stub_; ++k) {
      const int sx = axis == 0 ? x + dir * k : x, sy = axis == 0 ? y : y + dir * k;
      if (!free_.spec.Contains(sx, sy) || free_.at(sx, sy)) return false;
      if (!(thin_both_sides ? Thin(1 - axis, sx, sy) : NearFree(1 - axis, sx, sy))) return false;
    }
    return true;
  }
  // The tip of a thin wall standing across the line at (x, y): thin along the
  // line, and its end (with free space beyond) within max_thickness cells.
  bool Tip(int axis, int x, int y) const { return Thin(axis, x, y) && NearFree(1 - axis, x, y); }

 private:
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * w_ + x; }

  const Grid<uint8_t>& free_;
  int w_, min_stub_, max_thickness_, min_side_;
  std::vector<uint8_t> to_lo_[2], to_hi_[2];
};

}  // namespace

Grid<uint8_t> CloseWallGaps(const Grid<uint8_t>& free_in, const WallGapCells& cells) {
  const GridSpec& spec = free_in.spec;
  const int w = spec.width, h = spec.height;
  Grid<uint8_t> closed = free_in;
  if (cells.max_gap <= 0 || w == 0 || h == 0) return closed;
  // Walls and gaps are read on the free space opened by open_radius: free
  // structures narrower than 2 r + 1 cells (the white line inside a wall drawn
  // as two strokes, a robot's scan rays into unknown space, speckle) are no
  // space beside a wall. The closing is applied to the space as given.
  const int open_r = std::max(0, cells.open_radius);
  const Grid<uint8_t> free = open_r > 0 ? Dilate(Erode(free_in, open_r), open_r) : free_in;
  const GapGeometry g(free, cells);
  // Every free run of at most max_gap cells along a row or column, between a
  // wall stub on one side and a stub, a wall's tip or an exterior stub on the other, is closed.
  for (int axis = 0; axis < 2; ++axis) {
    const int lines = axis == 0 ? h : w, len = axis == 0 ? w : h;
    for (int line = 0; line < lines; ++line) {
      auto xy = [&](int i) { return axis == 0 ? std::make_pair(i, line) : std::make_pair(line, i); };
      for (int i = 0; i < len;) {
        const auto [x, y] = xy(i);
        if (!free.at(x, y)) {
          ++i;
          continue;
        }
        int j = i;
        while (j + 1 < len && free.at(xy(j + 1).first, xy(j + 1).second)) ++j;
        if (i > 0 && j + 1 < len && j - i + 1 <= cells.max_gap) {
          const auto [lx, ly] = xy(i - 1);
          const auto [rx, ry] = xy(j + 1);
          const bool stub_lo = g.Stub(axis, lx, ly, -1, true), stub_hi = g.Stub(axis, rx, ry, +1, true);
          const bool end_lo = stub_lo || g.Tip(axis, lx, ly) || g.Stub(axis, lx, ly, -1, false);
          const bool end_hi = stub_hi || g.Tip(axis, rx, ry) || g.Stub(axis, rx, ry, +1, false);
          if ((stub_lo && end_hi) || (stub_hi && end_lo)) {
            // The run, and the given free cells the opening removed at its ends (up to the real wall).
            int a = i, b = j;
            while (a > 0 && i - a < open_r && free_in.at(xy(a - 1).first, xy(a - 1).second)) --a;
            while (b + 1 < len && b - j < open_r && free_in.at(xy(b + 1).first, xy(b + 1).second)) ++b;
            for (int k = a; k <= b; ++k) closed.at(xy(k).first, xy(k).second) = 0;
          }
        }
        i = j + 1;
      }
    }
  }
  return closed;
}

namespace {

// The eight neighbours in raster order (the row above first), and the four
// of them that share an edge: the order in which FloodLabels breaks ties.
constexpr std::array<std::array<int, 2>, 8> kRasterEight = {
    {{-1, -1}, {0, -1}, {1, -1}, {-1, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}}};
constexpr std::array<std::array<int, 2>, 4> kRasterFour = {{{0, -1}, {-1, 0}, {1, 0}, {0, 1}}};

// Breadth-first growth of the labels into the unlabelled cells where
// open(cell index) holds, without limit.
template <class Open>
void FloodLabels(LabelGrid& labels, bool eight_connected, Open open) {
  if (eight_connected) {
    GrowLabels(labels, kRasterEight, -1, open);
  } else {
    GrowLabels(labels, kRasterFour, -1, open);
  }
}

// Labels (> 0) grow breadth-first into the unlabelled cells of the footprint
// (walls, obstacles) for up to `steps` cells. The outside competes too (label
// -1, from the cells just outside the footprint), so exterior walls are split
// at their middle, like interior walls between two rooms.
void GrowIntoWalls(LabelGrid& labels, const Grid<uint8_t>& footprint, int steps) {
  const GridSpec& spec = labels.spec;
  const auto four = NeighbourOffsets(Connectivity::kFour);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      if (labels.at(x, y) || footprint.at(x, y)) continue;
      for (const auto& [dx, dy] : four) {
        if (spec.Contains(x + dx, y + dy) && footprint.at(x + dx, y + dy)) {
          labels.at(x, y) = -1;
          break;
        }
      }
    }
  }
  GrowLabels(labels, four, steps, [&](size_t n) { return footprint.data[n] != 0; });
  for (int& v : labels.data) v = std::max(v, 0);
}

}  // namespace

GeometricRegionDetector::GeometricRegionDetector(GeometricDetectorOptions options) : options_(options) {
  options_.Check();
}

namespace {

// Wall cells: border (Eq. 2) or dense cells of the footprint, closed by
// lintels and partial-wall votes, kept where they reach the ceiling, with the
// gap between a wall's two scanned faces closed.
Grid<uint8_t> WallEvidence(const FloorMaps& maps, const GeometricDetectorOptions& options) {
  const GridSpec& spec = maps.spec;
  Grid<uint8_t> wall(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    const bool by_border = options.use_border && maps.border.data[c];
    const bool by_density = options.use_density && maps.density.data[c] >= options.wall_density;
    wall.data[c] = maps.footprint.data[c] && (by_border || by_density);
  }
  // A lintel (structure above door height, nothing at body height) closes its door opening: the room
  // behind is separate even when it is no wider than its door (closets, balconies, small bathrooms),
  // where the neck test of the merging step sees no neck. Open passages have no lintel and stay open.
  // Off in the density-only ablation, like the partial walls below, so that it measures the slices' worth.
  if (options.use_border && options.lintels_close_doors && maps.lintel.size() == spec.size()) {
    for (size_t c = 0; c < spec.size(); ++c) {
      if (maps.footprint.data[c] && maps.lintel.data[c]) wall.data[c] = 1;
    }
  }
  // Slice votes are the border map's evidence (Eq. 2) at a lower threshold: off with the border map.
  if (options.use_border && options.partial_wall_vote > 0 && maps.slices_kept > 0 &&
      maps.kept_votes.size() == spec.size() && maps.near_ceiling.size() == spec.size()) {
    const int need = std::max(1, static_cast<int>(std::ceil(options.partial_wall_vote * maps.slices_kept - 1e-9)));
    for (size_t c = 0; c < spec.size(); ++c) {
      if (maps.footprint.data[c] && maps.near_ceiling.data[c] && maps.kept_votes.data[c] >= need) wall.data[c] = 1;
    }
  }
  // Walls run up to the ceiling; wardrobes and shelves stop below it.
  if (options.wall_reaches_ceiling && maps.near_ceiling.size() == spec.size()) {
    for (size_t c = 0; c < spec.size(); ++c) wall.data[c] &= maps.near_ceiling.data[c];
  }
  // A scanned wall is two faces with nothing between them: close the gap (and
  // small holes of sparse sampling) so that free space cannot run inside it.
  if (options.wall_closing_m > 0) {
    const int r = std::max(1, static_cast<int>(std::lround(options.wall_closing_m / spec.cell_m)));
    wall = Erode(Dilate(wall, r), r);
    for (size_t c = 0; c < spec.size(); ++c) wall.data[c] &= maps.footprint.data[c];
  }
  return wall;
}

// The 8-connected pieces of the wall evidence and what tells furniture from wall.
struct WallComponents {
  LabelGrid comp;
  int n = 0;
  std::vector<size_t> area;             // cells
  std::vector<bool> touches_outside;    // reaches the footprint's edge
  std::vector<float> half_width;        // largest distance to free space, cells
  std::vector<int> bx0, by0, bx1, by1;  // bounding box, cells
};

WallComponents MeasureWallComponents(const Grid<uint8_t>& wall, const Grid<uint8_t>& footprint) {
  const GridSpec& spec = wall.spec;
  const int w = spec.width, h = spec.height;
  WallComponents wc;
  wc.n = ConnectedComponents(wall, wc.comp);
  const int n = wc.n;
  wc.area.assign(n + 1, 0);
  wc.touches_outside.assign(n + 1, false);
  wc.bx0.assign(n + 1, w), wc.by0.assign(n + 1, h), wc.bx1.assign(n + 1, -1), wc.by1.assign(n + 1, -1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int id = wc.comp.at(x, y);
      if (!id) continue;
      ++wc.area[id];
      for (const auto& [dx, dy] : NeighbourOffsets(Connectivity::kFour)) {
        if (wc.touches_outside[id]) break;
        const int nx = x + dx, ny = y + dy;
        if (!spec.Contains(nx, ny) || !footprint.at(nx, ny)) wc.touches_outside[id] = true;
      }
      wc.bx0[id] = std::min(wc.bx0[id], x);
      wc.by0[id] = std::min(wc.by0[id], y);
      wc.bx1[id] = std::max(wc.bx1[id], x);
      wc.by1[id] = std::max(wc.by1[id], y);
    }
  }
  // Furniture is compact; a piece of wall between two doors is just as small
  // but thin. The half-width of a component is its largest distance to free space.
  const Grid<float> inner = DistanceTransform(wall);
  wc.half_width.assign(n + 1, 0.0f);
  for (size_t c = 0; c < spec.size(); ++c) {
    if (wc.comp.data[c]) wc.half_width[wc.comp.data[c]] = std::max(wc.half_width[wc.comp.data[c]], inner.data[c]);
  }
  return wc;
}

// Furniture drawn as an outline (a hollow rectangle) is thin like a wall but
// encloses free space: within component `id`'s bounding box, the free cells
// that the box's border cannot reach without crossing it. A desk or a table
// outline has a modest interior that fills most of its box.
bool EnclosesFreeSpace(const WallComponents& wc, int id, double max_clutter_cells) {
  const GridSpec& spec = wc.comp.spec;
  const int x0 = wc.bx0[id] - 1, y0 = wc.by0[id] - 1, bw = wc.bx1[id] - wc.bx0[id] + 3,
            bh = wc.by1[id] - wc.by0[id] + 3;
  if (static_cast<double>(bw) * bh > 2.0 * max_clutter_cells) return false;
  std::vector<uint8_t> reached(static_cast<size_t>(bw) * bh, 0);
  std::vector<int> stack;
  auto blocked = [&](int lx, int ly) {
    const int x = x0 + lx, y = y0 + ly;
    return spec.Contains(x, y) && wc.comp.at(x, y) == id;
  };
  for (int lx = 0; lx < bw; ++lx) {
    for (int ly : {0, bh - 1}) stack.push_back(ly * bw + lx);
  }
  for (int ly = 0; ly < bh; ++ly) {
    for (int lx : {0, bw - 1}) stack.push_back(ly * bw + lx);
  }
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    const int lx = c % bw, ly = c / bw;
    if (reached[c] || blocked(lx, ly)) continue;
    reached[c] = 1;
    if (lx > 0) stack.push_back(c - 1);
    if (lx + 1 < bw) stack.push_back(c + 1);
    if (ly > 0) stack.push_back(c - bw);
    if (ly + 1 < bh) stack.push_back(c + bw);
  }
  size_t enclosed = 0;
  for (int ly = 0; ly < bh; ++ly)
    for (int lx = 0; lx < bw; ++lx) enclosed += !reached[static_cast<size_t>(ly) * bw + lx] && !blocked(lx, ly);
  const double interior = static_cast<double>(bw - 2) * (bh - 2) - static_cast<double>(wc.area[id]);
  return enclosed >= 4 && static_cast<double>(enclosed) * spec.CellArea() <= 1.0 && enclosed >= 0.5 * interior;
}

}  // namespace

Grid<uint8_t> GeometricRegionDetector::FreeSpace(const FloorMaps& maps) const {
  const GridSpec& spec = maps.spec;
  const Grid<uint8_t> wall = WallEvidence(maps, options_);
  // Obstacles that stand free inside the floor and are small are furniture.
  const WallComponents wc = MeasureWallComponents(wall, maps.footprint);
  const double max_clutter_cells = options_.clutter_max_area_m2 / spec.CellArea();
  const double speck_cells = 0.05 / spec.CellArea();
  std::vector<bool> encloses(wc.n + 1, false);
  for (int id = 1; id <= wc.n; ++id) {
    if (wc.touches_outside[id] || static_cast<double>(wc.area[id]) > max_clutter_cells) continue;
    encloses[id] = EnclosesFreeSpace(wc, id, max_clutter_cells);
  }
  const float min_half = static_cast<float>(options_.clutter_min_half_width_m / spec.cell_m);
  Grid<uint8_t> free(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    if (!maps.footprint.data[c]) continue;
    const int id = wc.comp.data[c];
    const bool small = id && !wc.touches_outside[id] && static_cast<double>(wc.area[id]) <= max_clutter_cells;
    // Compact: wide (half-width) or short for its width (length = area / width).
    const double width = 2.0 * std::max(0.5f, wc.half_width[id]);
    const bool compact = wc.half_width[id] >= min_half ||
                         static_cast<double>(wc.area[id]) / width <= options_.clutter_max_elongation * width;
    const bool clutter = small && (compact || encloses[id] || static_cast<double>(wc.area[id]) <= speck_cells);
    free.data[c] = !id || clutter;
  }
  return free;
}

namespace {
struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
};

int CellsOf(double m, double cell) { return static_cast<int>(std::lround(m / cell)); }

// Free space with the door-wide gaps of broken walls closed (CloseWallGaps), or as it is when that is off.
Grid<uint8_t> FreeWithGapsClosed(const Grid<uint8_t>& free_space, const GeometricDetectorOptions& options) {
  if (options.wall_gap_max_m <= 0) return free_space;
  const double cell = free_space.spec.cell_m;
  WallGapCells gap_cells;
  gap_cells.max_gap = CellsOf(options.wall_gap_max_m, cell);
  gap_cells.min_stub = std::max(1, CellsOf(options.wall_gap_min_stub_m, cell));
  gap_cells.max_thickness = std::max(1, CellsOf(options.wall_gap_max_thickness_m, cell));
  gap_cells.min_side = CellsOf(options.wall_gap_min_side_m, cell);
  gap_cells.open_radius = std::max(0, CellsOf(options.wall_gap_open_m, cell));
  return CloseWallGaps(free_space, gap_cells);
}

// The basins of the watershed on -D and where they meet.
struct Basins {
  LabelGrid basin;                   // 1..n per free cell
  std::vector<float> peak = {0.0f};  // per basin: its largest distance to a wall (cells)
  std::vector<size_t> area = {0};    // per basin: cells
  // (a, b) with a < b, packed as a << 32 | b -> the highest distance where they meet, and that cell.
  std::unordered_map<uint64_t, std::pair<float, uint32_t>> saddle;
  int count() const { return static_cast<int>(peak.size()) - 1; }
};

uint64_t PairKey(int a, int b) {
  return (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
}

// Watershed on -D: cells in order of decreasing distance (counting sort on
// quarter-cell steps), each joining the basin of its highest-peaked labelled
// neighbour, or starting a basin of its own.
Basins Watershed(const Grid<uint8_t>& free, const Grid<float>& dist) {
  const GridSpec& spec = free.spec;
  const int w = spec.width, h = spec.height;
  float max_d = 0;
  for (size_t c = 0; c < spec.size(); ++c) {
    if (free.data[c]) max_d = std::max(max_d, dist.data[c]);
  }
  const int levels = static_cast<int>(max_d * 4) + 2;
  std::vector<uint32_t> bucket_start(levels + 1, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    if (free.data[c]) ++bucket_start[levels - 1 - static_cast<int>(dist.data[c] * 4)];
  }
  for (int i = 0, acc = 0; i <= levels; ++i) {
    const int count = i < levels ? static_cast<int>(bucket_start[i]) : 0;
    bucket_start[i] = static_cast<uint32_t>(acc);
    acc += count;
  }
  std::vector<uint32_t> order(bucket_start[levels]);
  {
    std::vector<uint32_t> fill(bucket_start.begin(), bucket_start.end() - 1);
    for (size_t c = 0; c < spec.size(); ++c) {
      if (free.data[c]) order[fill[levels - 1 - static_cast<int>(dist.data[c] * 4)]++] = static_cast<uint32_t>(c);
    }
  }
  Basins out;
  out.basin = LabelGrid(spec, 0);
  for (uint32_t c : order) {
    const int x = static_cast<int>(c % w), y = static_cast<int>(c / w);
    int best = 0;
    int seen[8];
    int nseen = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        const int b = out.basin.at(nx, ny);
        if (!b) continue;
        if (!best || out.peak[b] > out.peak[best]) best = b;
        bool dup = false;
        for (int k = 0; k < nseen; ++k) dup |= seen[k] == b;
        if (!dup) seen[nseen++] = b;
      }
    }
    if (!best) {
      best = static_cast<int>(out.peak.size());
      out.peak.push_back(dist.data[c]);
      out.area.push_back(0);
    }
    out.basin.data[c] = best;
    ++out.area[best];
    for (int k = 0; k < nseen; ++k) {
      if (seen[k] == best) continue;
      out.saddle.emplace(PairKey(best, seen[k]), std::make_pair(dist.data[c], c));  // first meeting is the highest
    }
  }
  return out;
}

// Basins merged through passages that are not doors, widest passage first.
struct MergedBasins {
  UnionFind uf{0};
  std::vector<double> area_m2;                    // per root: area, walls included where rooms take them
  std::vector<std::pair<float, uint64_t>> doors;  // the separations kept: (width, basin pair)
};

MergedBasins MergeBasins(const Basins& basins, const FloorMaps& maps, const GeometricDetectorOptions& options) {
  const GridSpec& spec = maps.spec;
  const double cell = spec.cell_m;
  const int n = basins.count();
  std::vector<std::pair<float, uint64_t>> pairs;
  pairs.reserve(basins.saddle.size());
  for (const auto& [key, s] : basins.saddle) pairs.emplace_back(s.first, key);
  std::sort(pairs.begin(), pairs.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  // Lintel evidence around a neck (3D only).
  const bool lintels = options.door_needs_lintel && maps.lintel.size() == spec.size() &&
                       std::any_of(maps.lintel.data.begin(), maps.lintel.data.end(), [](uint8_t v) { return v != 0; });
  auto lintel_near = [&](uint64_t key, float s) {
    const uint32_t c = basins.saddle.at(key).second;
    const int x = static_cast<int>(c % spec.width), y = static_cast<int>(c / spec.width);
    const int r = static_cast<int>(std::ceil(s)) + 3;
    int count = 0;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (spec.Contains(x + dx, y + dy) && maps.lintel.at(x + dx, y + dy)) ++count;
    return count >= options.lintel_min_cells;
  };
  MergedBasins out;
  out.uf = UnionFind(n + 1);
  std::vector<float> comp_peak = basins.peak;
  out.area_m2.resize(size_t(n) + 1);
  for (int b = 0; b <= n; ++b) out.area_m2[b] = static_cast<double>(basins.area[b]) * spec.CellArea();
  // In 3D the rooms take their share of the walls around them (below), and a
  // room's area is measured to the wall centre lines: the minimum room area is
  // checked on that area, so a closet whose free interior is under 1 m² (its
  // shelves are obstacles) but whose room is not stays a room.
  if (options.grow_into_walls && options.wall_growth_m > 0) {
    LabelGrid grown = basins.basin;
    GrowIntoWalls(grown, maps.footprint, CellsOf(options.wall_growth_m, cell));
    for (size_t c = 0; c < spec.size(); ++c) {
      if (grown.data[c] && !basins.basin.data[c]) out.area_m2[size_t(grown.data[c])] += spec.CellArea();
    }
  }
  const float door_half = static_cast<float>(options.door_max_width_m / 2 / cell);
  const float contrast = static_cast<float>(options.door_contrast_m / cell);
  for (const auto& [s, key] : pairs) {
    const int a = out.uf.Find(static_cast<int>(key >> 32)), b = out.uf.Find(static_cast<int>(key & 0xffffffffu));
    if (a == b) continue;
    const bool narrow = s < door_half;
    const bool both_wider = std::min(comp_peak[a], comp_peak[b]) - s >= contrast;
    const bool both_big = out.area_m2[a] >= options.min_room_area_m2 && out.area_m2[b] >= options.min_room_area_m2;
    if (narrow && both_wider && both_big && (!lintels || lintel_near(key, s))) {
      out.doors.emplace_back(s, key);
      continue;
    }
    out.uf.parent[b] = a;
    comp_peak[a] = std::max(comp_peak[a], comp_peak[b]);
    out.area_m2[a] += out.area_m2[b];
  }
  return out;
}

// Regions: the merged roots with enough area (and, in 3D, enough floor seen),
// numbered 1.. in scan order of their first cell. `region_of` maps a root to
// its region (0: none).
LabelGrid LabelRegions(const Basins& basins, MergedBasins& merged, const FloorMaps& maps,
                       const GeometricDetectorOptions& options, std::vector<int>& region_of, int& regions) {
  const GridSpec& spec = maps.spec;
  const int n = basins.count();
  // Space where the scanner saw no floor at all is not a room: the hollow
  // between the two scanned faces of a thick wall has no point, yet it is
  // free space inside the footprint (a hole it fills). Under furniture the
  // floor is hidden too, but a room shows its floor around it.
  std::vector<size_t> seen_cells(n + 1, 0), free_cells(n + 1, 0);
  const bool check_seen = options.min_floor_seen_share > 0 && maps.floor_seen.size() == spec.size();
  if (check_seen) {
    for (size_t c = 0; c < spec.size(); ++c) {
      if (!basins.basin.data[c]) continue;
      const int root = merged.uf.Find(basins.basin.data[c]);
      ++free_cells[root];
      seen_cells[root] += maps.floor_seen.data[c] != 0;
    }
  }
  region_of.assign(size_t(n) + 1, 0);
  regions = 0;
  LabelGrid labels(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    const int b = basins.basin.data[c];
    if (!b) continue;
    const int root = merged.uf.Find(b);
    if (merged.area_m2[root] < options.min_room_area_m2) continue;
    if (check_seen &&
        static_cast<double>(seen_cells[root]) < options.min_floor_seen_share * static_cast<double>(free_cells[root]))
      continue;
    if (!region_of[root]) region_of[root] = ++regions;
    labels.data[c] = region_of[root];
  }
  return labels;
}

// The flood leaks a room's label through its door into the narrow margin
// along the next room's walls (those cells are lower than the door). Each
// region is cut down to its core, the cells wider than its widest door, and
// the cores grow back through the regions breadth-first, so that every cell
// goes to the room it is nearest to without passing a door.
void CutLeaksThroughDoors(LabelGrid& labels, const Grid<float>& dist, MergedBasins& merged,
                          const std::vector<int>& region_of, int regions) {
  const GridSpec& spec = labels.spec;
  std::vector<float> door_level(regions + 1, -1.0f);
  for (const auto& [s, key] : merged.doors) {
    for (int b : {static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)}) {
      const int r = region_of[merged.uf.Find(b)];
      if (r) door_level[r] = std::max(door_level[r], s);
    }
  }
  LabelGrid grown(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    const int r = labels.data[c];
    if (r && dist.data[c] > door_level[r] + 0.5f) grown.data[c] = r;
  }
  FloodLabels(grown, /*eight_connected=*/true, [&](size_t n) { return labels.data[n] != 0; });
  for (size_t c = 0; c < spec.size(); ++c) {
    if (labels.data[c] && grown.data[c]) labels.data[c] = grown.data[c];
  }
}

// Scores: the share of a region's boundary that is wall rather than an open
// cut to another region, and its size.
std::vector<double> RegionScores(const LabelGrid& labels, int regions) {
  const GridSpec& spec = labels.spec;
  std::vector<size_t> wall_edge(regions + 1, 0), cut_edge(regions + 1, 0), cells(regions + 1, 0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const int r = labels.at(x, y);
      if (!r) continue;
      ++cells[r];
      for (const auto& [dx, dy] : NeighbourOffsets(Connectivity::kFour)) {
        const int nx = x + dx, ny = y + dy;
        const int other = spec.Contains(nx, ny) ? labels.at(nx, ny) : 0;
        if (other == r) continue;
        (other ? cut_edge : wall_edge)[r] += 1;
      }
    }
  }
  std::vector<double> scores(regions);
  for (int r = 1; r <= regions; ++r) {
    const double closed = static_cast<double>(wall_edge[r]) / std::max<size_t>(1, wall_edge[r] + cut_edge[r]);
    const double size = std::min(1.0, static_cast<double>(cells[r]) * spec.CellArea() / 6.0);
    scores[r - 1] = std::clamp(0.55 * closed + 0.45 * size, 0.0, 1.0);
  }
  return scores;
}

}  // namespace

Grid<uint8_t> FloorVoids(const Grid<uint8_t>& free_space, const FloorMaps& maps, double min_core_m2,
                         double clearance_m) {
  const GridSpec& spec = free_space.spec;
  if (min_core_m2 <= 0 || maps.floor_seen.size() != spec.size() || maps.density.size() != spec.size() ||
      maps.underside_seen.size() != spec.size()) {
    return {};
  }
  // Under furniture the floor is hidden too, but the furniture itself is
  // seen; far from a scanner the floor points thin out, but do not stop; in a
  // room no scanner entered the floor is missing, but the ceiling of the room
  // below is there.
  Grid<uint8_t> unseen(spec, 0), not_floor(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    not_floor.data[c] = !maps.floor_seen.data[c];
    unseen.data[c] =
        free_space.data[c] && not_floor.data[c] && maps.density.data[c] <= 0.0f && !maps.underside_seen.data[c];
  }
  int n = 0;
  const LabelGrid pieces = LabelComponents(
      spec, Connectivity::kFour, [&](int x, int y) { return unseen.at(x, y) != 0; }, &n);
  if (n == 0) return {};
  const Grid<float> to_floor = DistanceTransform(not_floor);  // cells to the nearest floor point
  const float clearance = static_cast<float>(clearance_m / spec.cell_m);
  std::vector<size_t> core(size_t(n) + 1, 0);
  for (size_t c = 0; c < spec.size(); ++c) {
    if (pieces.data[c] && to_floor.data[c] >= clearance) ++core[size_t(pieces.data[c])];
  }
  const double min_cells = min_core_m2 / spec.CellArea();
  std::vector<uint8_t> is_void(size_t(n) + 1, 0);
  bool any = false;
  for (int id = 1; id <= n; ++id) {
    is_void[size_t(id)] = static_cast<double>(core[size_t(id)]) >= min_cells;
    any |= is_void[size_t(id)] != 0;
  }
  if (!any) return {};
  Grid<uint8_t> voids(spec, 0);
  for (size_t c = 0; c < spec.size(); ++c) voids.data[c] = is_void[size_t(pieces.data[c])];
  return voids;
}

DetectedRegions GeometricRegionDetector::Detect(const FloorMaps& maps_in) const {
  // A void leaves the footprint first: rooms end at its walls, and the
  // growth into walls splits those at their middle, as at the outline.
  Grid<uint8_t> free_space = FreeSpace(maps_in);
  Grid<uint8_t> voids = FloorVoids(free_space, maps_in, options_.void_min_core_m2, options_.void_clearance_m);
  std::optional<FloorMaps> without_voids;
  if (!voids.data.empty()) {
    without_voids = maps_in;
    for (size_t c = 0; c < voids.size(); ++c) {
      if (voids.data[c]) without_voids->footprint.data[c] = 0;
    }
  }
  const FloorMaps& maps = without_voids ? *without_voids : maps_in;
  DetectedRegions result;
  if (without_voids) {
    const size_t cells = size_t(std::count(voids.data.begin(), voids.data.end(), uint8_t{1}));
    result.notes.push_back("floor " + std::to_string(maps.floor_index) + ": " +
                           std::to_string(std::lround(double(cells) * maps.spec.CellArea())) +
                           " m2 of open space where no floor was seen (a void over a double-height room, a "
                           "stairwell) is part of no room");
  }
  result.voids = std::move(voids);
  if (without_voids) free_space = FreeSpace(maps);  // the walls around a void now touch the outside
  const Grid<uint8_t> free = FreeWithGapsClosed(free_space, options_);
  const Grid<float> dist = DistanceTransform(free);  // in cells
  const Basins basins = Watershed(free, dist);
  MergedBasins merged = MergeBasins(basins, maps, options_);
  std::vector<int> region_of;
  int regions = 0;
  LabelGrid labels = LabelRegions(basins, merged, maps, options_, region_of, regions);
  CutLeaksThroughDoors(labels, dist, merged, region_of, regions);
  result.scores = RegionScores(labels, regions);
  // The closed gaps are free space: they go to the room beside them, and so
  // do the pockets they cut off that were too small to be rooms.
  if (options_.wall_gap_max_m > 0) {
    FloodLabels(labels, /*eight_connected=*/false, [&](size_t n) { return free_space.data[n] != 0; });
  }
  // Rooms take the walls around them (synthetic truth is wall centre lines).
  if (options_.grow_into_walls && options_.wall_growth_m > 0) {
    GrowIntoWalls(labels, maps.footprint, CellsOf(options_.wall_growth_m, maps.spec.cell_m));
  }
  result.labels = std::move(labels);
  result.free_space = std::move(free_space);
  if (regions == 0) result.notes.push_back("no room found on floor " + std::to_string(maps.floor_index));
  return result;
}

}  // namespace openplace
