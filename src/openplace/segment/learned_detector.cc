#include "openplace/segment/learned_detector.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include "openplace/segment/components.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

float Quantised(float v) { return std::clamp(std::nearbyint(v * 255.0f), 0.0f, 255.0f) / 255.0f; }

// Bilinear sample of plane `c` of `m` at the centre of map cell (x, y), the
// network's cells being `pool` map cells wide.
float Bilinear(const FeatureMap& m, int c, int x, int y, int pool) {
  const double u = (x + 0.5) / pool - 0.5, v = (y + 0.5) / pool - 0.5;
  const int x0 = std::clamp(int(std::floor(u)), 0, m.width - 1), y0 = std::clamp(int(std::floor(v)), 0, m.height - 1);
  const int x1 = std::min(x0 + 1, m.width - 1), y1 = std::min(y0 + 1, m.height - 1);
  const float fx = float(std::clamp(u - x0, 0.0, 1.0)), fy = float(std::clamp(v - y0, 0.0, 1.0));
  const float top = m.at(c, x0, y0) * (1 - fx) + m.at(c, x1, y0) * fx;
  const float bottom = m.at(c, x0, y1) * (1 - fx) + m.at(c, x1, y1) * fx;
  return top * (1 - fy) + bottom * fy;
}

void Softmax(FeatureMap& logits) {
  const size_t plane = size_t(logits.height) * size_t(logits.width);
  for (size_t i = 0; i < plane; ++i) {
    float top = -INFINITY;
    for (int c = 0; c < logits.channels; ++c) top = std::max(top, logits.Plane(c)[i]);
    float sum = 0;
    for (int c = 0; c < logits.channels; ++c) sum += (logits.Plane(c)[i] = std::exp(logits.Plane(c)[i] - top));
    for (int c = 0; c < logits.channels; ++c) logits.Plane(c)[i] /= sum;
  }
}

// Seeds: components of confident interior, big enough to be a room's core.
LabelGrid Seeds(const CellProbabilities& p, const LearnedDetectorOptions& o, int& count) {
  const GridSpec& spec = p.interior.spec;
  int n = 0;
  LabelGrid comp = LabelComponents(
      spec, Connectivity::kFour, [&](int x, int y) { return p.interior.at(x, y) >= float(o.seed_interior); }, &n);
  std::vector<int> area(size_t(n) + 1, 0), renumber(size_t(n) + 1, 0);
  for (const int32_t l : comp.data) ++area[size_t(l)];
  const int min_cells = std::max(1, int(std::ceil(o.seed_min_area_m2 / spec.CellArea())));
  count = 0;
  for (int l = 1; l <= n; ++l) renumber[size_t(l)] = area[size_t(l)] >= min_cells ? ++count : 0;
  for (int32_t& l : comp.data) l = renumber[size_t(l)];
  return comp;
}

}  // namespace

void FloodByInterior(LabelGrid& labels, const Grid<float>& interior, const Grid<uint8_t>& allowed) {
  // A bucket queue over 256 levels of 1 - P(interior): each allowed cell
  // goes to the label that reaches it over the lowest ridge.
  const GridSpec& spec = labels.spec;
  std::vector<std::vector<int>> buckets(256);
  int current = 0;  // the lowest level that may hold cells
  auto level = [&](size_t n) { return std::clamp(int((1.0f - interior.data[n]) * 255.0f), 0, 255); };
  const auto offsets = NeighbourOffsets(Connectivity::kFour);
  auto push_neighbours = [&](int x, int y) {
    for (const auto& [dx, dy] : offsets) {
      const int nx = x + dx, ny = y + dy;
      if (!spec.Contains(nx, ny) || labels.at(nx, ny) != 0 || !allowed.at(nx, ny)) continue;
      const int l = level(size_t(ny) * size_t(spec.width) + size_t(nx));
      buckets[size_t(l)].push_back(ny * spec.width + nx);
      current = std::min(current, l);
    }
  };
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x)
      if (labels.at(x, y) != 0) push_neighbours(x, y);
  while (true) {
    while (current < 256 && buckets[size_t(current)].empty()) ++current;
    if (current == 256) break;
    const int c = buckets[size_t(current)].back();
    buckets[size_t(current)].pop_back();
    const int x = c % spec.width, y = c / spec.width;
    if (labels.at(x, y) != 0) continue;
    for (const auto& [dx, dy] : offsets) {
      const int nx = x + dx, ny = y + dy;
      if (spec.Contains(nx, ny) && labels.at(nx, ny) != 0) labels.at(x, y) = labels.at(nx, ny);
    }
    push_neighbours(x, y);
  }
}

void LearnedDetectorOptions::Check() const {
  Require(seed_interior > 0 && seed_interior <= 1, "learned detector: seed_interior must be in (0, 1]");
  Require(seed_min_area_m2 >= 0, "learned detector: seed_min_area_m2 must be >= 0");
  Require(room_max_outside > 0 && room_max_outside <= 1, "learned detector: room_max_outside must be in (0, 1]");
  Require(min_region_area_m2 >= 0, "learned detector: min_region_area_m2 must be >= 0");
  Require(fused_boundary > 0 && fused_boundary <= 1, "learned detector: fused_boundary must be in (0, 1]");
}

FeatureMap RegionNetInput(const FloorMaps& maps, double net_cell_m, int* pool_out) {
  const GridSpec& spec = maps.spec;
  const int pool = std::max(1, int(std::lround(net_cell_m / spec.cell_m)));
  if (pool_out != nullptr) *pool_out = pool;
  FeatureMap in(4, (spec.height + pool - 1) / pool, (spec.width + pool - 1) / pool);
  auto value = [&](int channel, size_t n) -> float {
    switch (channel) {
      case 0:
        return maps.density.data.empty() ? 0.0f : maps.density.data[n];
      case 1:
        return !maps.border.data.empty() && maps.border.data[n] != 0 ? 1.0f : 0.0f;
      case 2:
        return maps.combined.data.empty() ? 0.0f : maps.combined.data[n];
      default:
        return !maps.footprint.data.empty() && maps.footprint.data[n] != 0 ? 1.0f : 0.0f;
    }
  };
  for (int c = 0; c < 4; ++c) {
    for (int y = 0; y < spec.height; ++y) {
      for (int x = 0; x < spec.width; ++x) {
        float& cell = in.at(c, x / pool, y / pool);
        cell = std::max(cell, value(c, size_t(y) * size_t(spec.width) + size_t(x)));
      }
    }
  }
  for (float& v : in.data) v = Quantised(v);
  return in;
}

CellProbabilities PredictCells(const RegionNet& net, const FloorMaps& maps) {
  Require(net.Classes() == 4 && net.Inputs() == 4, "region network: expected 4 inputs and 4 classes, the model has " +
                                                       std::to_string(net.Inputs()) + " and " +
                                                       std::to_string(net.Classes()));
  int pool = 1;
  FeatureMap probs = net.Forward(RegionNetInput(maps, net.CellSize(), &pool));
  Softmax(probs);
  CellProbabilities p;
  Grid<float>* planes[4] = {&p.outside, &p.interior, &p.boundary, &p.door};
  for (int c = 0; c < 4; ++c) {
    *planes[c] = Grid<float>(maps.spec, 0.0f);
    for (int y = 0; y < maps.spec.height; ++y) {
      for (int x = 0; x < maps.spec.width; ++x) planes[c]->at(x, y) = Bilinear(probs, c, x, y, pool);
    }
  }
  return p;
}

DetectedRegions RoomsFromProbabilities(const CellProbabilities& p, const LearnedDetectorOptions& o) {
  o.Check();
  const GridSpec& spec = p.interior.spec;
  DetectedRegions result;
  result.free_space = Grid<uint8_t>(spec, 0);
  for (size_t n = 0; n < spec.size(); ++n) result.free_space.data[n] = p.outside.data[n] < float(o.room_max_outside);
  int seeds = 0;
  LabelGrid labels = Seeds(p, o, seeds);
  FloodByInterior(labels, p.interior, result.free_space);
  // Regions too small to be rooms are dropped; the rest are renumbered 1..n.
  std::vector<int> area(size_t(seeds) + 1, 0), renumber(size_t(seeds) + 1, 0);
  std::vector<double> interior(size_t(seeds) + 1, 0.0);
  for (size_t n = 0; n < spec.size(); ++n) {
    ++area[size_t(labels.data[n])];
    interior[size_t(labels.data[n])] += p.interior.data[n];
  }
  const int min_cells = int(std::ceil(o.min_region_area_m2 / spec.CellArea()));
  int regions = 0;
  for (int l = 1; l <= seeds; ++l) {
    if (area[size_t(l)] < std::max(1, min_cells)) continue;
    renumber[size_t(l)] = ++regions;
    result.scores.push_back(interior[size_t(l)] / area[size_t(l)]);
  }
  for (int32_t& l : labels.data) l = renumber[size_t(l)];
  result.labels = std::move(labels);
  return result;
}

LearnedRegionDetector::LearnedRegionDetector(std::shared_ptr<const RegionNet> net, LearnedDetectorOptions options)
    : net_(std::move(net)), options_(options) {
  Require(net_ != nullptr, "learned detector: no network");
  options_.Check();
}

DetectedRegions LearnedRegionDetector::Detect(const FloorMaps& maps) const {
  DetectedRegions result = RoomsFromProbabilities(PredictCells(*net_, maps), options_);
  if (result.scores.empty()) result.notes.push_back("no room found on floor " + std::to_string(maps.floor_index));
  return result;
}

FusedRegionDetector::FusedRegionDetector(std::shared_ptr<const RegionNet> net, GeometricDetectorOptions geometric,
                                         LearnedDetectorOptions options)
    : net_(std::move(net)), geometric_(geometric), options_(options) {
  Require(net_ != nullptr, "fused detector: no network");
  options_.Check();
}

DetectedRegions FusedRegionDetector::Detect(const FloorMaps& maps) const {
  const CellProbabilities p = PredictCells(*net_, maps);
  FloorMaps fused = maps;
  if (fused.border.data.empty()) fused.border = Grid<uint8_t>(maps.spec, 0);
  for (size_t n = 0; n < maps.spec.size(); ++n) {
    if (p.boundary.data[n] + p.door.data[n] >= float(options_.fused_boundary)) fused.border.data[n] = 1;
  }
  DetectedRegions result = geometric_.Detect(fused);
  if (options_.fused_extent) {
    // The rooms also take the cells the network reads as inside some room
    // (it learned that rooms reach the middle of their walls).
    Grid<uint8_t> inside(maps.spec, 0);
    for (size_t n = 0; n < maps.spec.size(); ++n) inside.data[n] = p.outside.data[n] < float(options_.room_max_outside);
    if (!result.voids.data.empty()) {
      // A void is outside to this floor's rooms: the walls around it (which
      // the network reads as inside, with rooms on both sides) go only as far
      // as they are nearer a floor point than the void.
      Grid<uint8_t> not_void(maps.spec, 0), not_floor(maps.spec, 0);
      for (size_t n = 0; n < maps.spec.size(); ++n) {
        not_void.data[n] = !result.voids.data[n];
        not_floor.data[n] = !maps.floor_seen.data[n];
      }
      const Grid<float> to_void = DistanceTransform(not_void), to_floor = DistanceTransform(not_floor);
      for (size_t n = 0; n < maps.spec.size(); ++n) inside.data[n] &= to_void.data[n] > to_floor.data[n];
    }
    FloodByInterior(result.labels, p.interior, inside);
  }
  return result;
}

}  // namespace openplace
