#include "openplace/segment/open_plan.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "openplace/segment/components.h"
#include "openplace/util/error.h"

namespace openplace {

void OpenPlanOptions::Check() const {
  Require(min_gain_nats >= 0, "open plan: min_gain_nats must be >= 0");
  Require(smoothing > 0, "open plan: smoothing must be > 0");
  Require(min_part_area_m2 >= 0 && min_part_width_m >= 0, "open plan: part sizes must be >= 0");
  Require(max_height_m > min_height_m, "open plan: max_height_m must exceed min_height_m");
  Require(min_object_points >= 1, "open plan: min_object_points must be >= 1");
  Require(object_cell_m > 0, "open plan: object_cell_m must be > 0");
}

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct Object {
  int region = 0;
  int cls = 0;
  size_t points = 0;
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x;
  double max_x = -std::numeric_limits<double>::infinity(), max_y = max_x;
  double sum_x = 0, sum_y = 0;
  void Add(double x, double y, size_t n = 1) {
    points += n;
    sum_x += x * double(n);
    sum_y += y * double(n);
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  }
  void Merge(const Object& o) {
    points += o.points;
    sum_x += o.sum_x;
    sum_y += o.sum_y;
    min_x = std::min(min_x, o.min_x);
    max_x = std::max(max_x, o.max_x);
    min_y = std::min(min_y, o.min_y);
    max_y = std::max(max_y, o.max_y);
  }
  double Centre(int axis) const { return (axis == 0 ? sum_x : sum_y) / double(points); }
  double Low(int axis) const { return axis == 0 ? min_x : min_y; }
  double High(int axis) const { return axis == 0 ? max_x : max_y; }
};

// The region's cells: bounding box and the number of cells per column and row.
struct RegionCells {
  int min_x = std::numeric_limits<int>::max(), min_y = min_x, max_x = -1, max_y = -1;
  size_t cells = 0;
  std::vector<size_t> per_column, per_row;
};

std::vector<RegionCells> CountRegionCells(const LabelGrid& labels, int count) {
  std::vector<RegionCells> out(size_t(count) + 1);
  const GridSpec& s = labels.spec;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const int r = labels.at(x, y);
      if (r <= 0 || r > count) continue;
      RegionCells& c = out[size_t(r)];
      c.min_x = std::min(c.min_x, x);
      c.max_x = std::max(c.max_x, x);
      c.min_y = std::min(c.min_y, y);
      c.max_y = std::max(c.max_y, y);
      ++c.cells;
    }
  }
  for (auto& c : out) {
    if (c.cells == 0) continue;
    c.per_column.assign(size_t(c.max_x - c.min_x + 1), 0);
    c.per_row.assign(size_t(c.max_y - c.min_y + 1), 0);
  }
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      const int r = labels.at(x, y);
      if (r <= 0 || r > count) continue;
      RegionCells& c = out[size_t(r)];
      ++c.per_column[size_t(x - c.min_x)];
      ++c.per_row[size_t(y - c.min_y)];
    }
  }
  return out;
}

// The objects of every region: points of a known class on the floor, grouped
// by instance id, or without one into connected cells of one class.
std::vector<Object> FindObjects(const std::vector<Eigen::Vector3f>& positions, const PointCloud& labelled,
                                const std::vector<uint32_t>& candidates, const FloorBand& band,
                                const std::vector<int>& class_of_label, const OpenPlanOptions& options,
                                const LabelGrid& labels) {
  const GridSpec& spec = labels.spec;
  const double z_lo = band.z_floor + options.min_height_m, z_hi = band.z_floor + options.max_height_m;
  const bool instances = labelled.has_instances();
  const double coarse = std::max(options.object_cell_m, spec.cell_m);
  const int64_t row = int64_t(spec.width * spec.cell_m / coarse) + 2;
  const auto key_of = [](int region, int cls, int64_t part) {
    return (uint64_t(uint32_t(region)) << 44) ^ (uint64_t(uint32_t(cls) & 0xfff) << 32) ^ uint64_t(uint32_t(part));
  };
  struct Part {
    Object object;
    int64_t cx = 0, cy = 0;  // coarse cell (points without an instance id)
  };
  // Points with an instance id (>= 0) are grouped by it; the others (no ids,
  // or a negative id: "not annotated") by coarse cell, joined below.
  std::unordered_map<uint64_t, Part> by_instance, by_cell;
  by_instance.reserve(1024);
  for (const uint32_t i : candidates) {
    const Eigen::Vector3f& p = positions[i];
    if (p.z() < z_lo || p.z() > z_hi) continue;
    const int32_t label = labelled.labels[i];
    if (label < 0 || size_t(label) >= class_of_label.size() || class_of_label[size_t(label)] < 0) continue;
    const int x = spec.CellX(p.x()), y = spec.CellY(p.y());
    if (!spec.Contains(x, y)) continue;
    const int region = labels.at(x, y);
    if (region <= 0) continue;
    const int cls = class_of_label[size_t(label)];
    Part* entry = nullptr;
    if (instances && labelled.instances[i] >= 0) {
      entry = &by_instance[key_of(region, cls, labelled.instances[i])];
    } else {
      const int64_t cx = int64_t(std::floor((p.x() - spec.origin_x) / coarse));
      const int64_t cy = int64_t(std::floor((p.y() - spec.origin_y) / coarse));
      entry = &by_cell[key_of(region, cls, cy * row + cx)];
      entry->cx = cx;
      entry->cy = cy;
    }
    entry->object.region = region;
    entry->object.cls = cls;
    entry->object.Add(p.x(), p.y());
  }
  std::vector<Object> objects;
  for (auto& [key, part] : by_instance) objects.push_back(part.object);
  // Coarse cells of one class and region that touch (8-neighbours) are one object.
  std::unordered_map<uint64_t, size_t> index;
  std::vector<const Part*> list;
  for (auto& [key, part] : by_cell) {
    index[key] = list.size();
    list.push_back(&part);
  }
  std::vector<size_t> parent(list.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = i;
  const auto find = [&](size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (size_t i = 0; i < list.size(); ++i) {
    const Part& p = *list[i];
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const auto it = index.find(key_of(p.object.region, p.object.cls, (p.cy + dy) * row + (p.cx + dx)));
        if (it != index.end()) parent[find(i)] = find(it->second);
      }
    }
  }
  std::unordered_map<size_t, size_t> root_object;
  for (size_t i = 0; i < list.size(); ++i) {
    const size_t root = find(i);
    const auto [it, added] = root_object.emplace(root, objects.size());
    if (added) {
      objects.push_back(list[i]->object);
    } else {
      objects[it->second].Merge(list[i]->object);
    }
  }
  std::erase_if(objects, [&](const Object& o) { return o.points < size_t(options.min_object_points); });
  // A fixed order (the hash map's is not): by region, class, then position.
  std::sort(objects.begin(), objects.end(), [](const Object& a, const Object& b) {
    if (a.region != b.region) return a.region < b.region;
    if (a.cls != b.cls) return a.cls < b.cls;
    if (a.min_x != b.min_x) return a.min_x < b.min_x;
    return a.min_y < b.min_y;
  });
  return objects;
}

// Whether the cells of `region` on each side of the line are (almost) one
// 4-connected piece: a straight cut through an L-shaped region can leave a
// side in pieces, which would not be one room.
bool SidesAreWhole(const LabelGrid& labels, int region, const RegionCells& cells, int axis, double line_m) {
  GridSpec sub = labels.spec;
  sub.origin_x = labels.spec.origin_x + cells.min_x * labels.spec.cell_m;
  sub.origin_y = labels.spec.origin_y + cells.min_y * labels.spec.cell_m;
  sub.width = cells.max_x - cells.min_x + 1;
  sub.height = cells.max_y - cells.min_y + 1;
  for (const bool below : {true, false}) {
    const auto in = [&](int x, int y) {
      if (labels.at(x + cells.min_x, y + cells.min_y) != region) return false;
      const Vec2 c = sub.CellCenter(x, y);
      return ((axis == 0 ? c.x() : c.y()) < line_m) == below;
    };
    int count = 0;
    const LabelGrid parts = LabelComponents(sub, Connectivity::kFour, in, &count);
    if (count <= 1) continue;
    std::vector<size_t> size(size_t(count) + 1, 0);
    for (const int32_t v : parts.data) ++size[size_t(v)];
    size[0] = 0;
    const size_t largest = *std::max_element(size.begin(), size.end());
    size_t total = 0;
    for (const size_t s : size) total += s;
    if (double(largest) < 0.95 * double(total)) return false;
  }
  return true;
}

// Label id -> class index of the contents (-1: a class the contents do not know).
std::vector<int> ClassOfLabel(const PointCloud& labelled, const std::map<std::string, int>& class_index) {
  int max_label = 0;
  for (const auto& [label, name] : labelled.class_names) max_label = std::max(max_label, label);
  std::vector<int> class_of_label(size_t(max_label) + 1, -1);
  for (const auto& [label, name] : labelled.class_names) {
    const auto it = class_index.find(Lower(name));
    if (label >= 0 && it != class_index.end()) class_of_label[size_t(label)] = it->second;
  }
  return class_of_label;
}

std::map<std::string, int> ContentClasses(const RoomContents& contents) {
  std::map<std::string, int> class_index;
  for (const auto& [type, counts] : contents.expected_count) {
    for (const auto& [cls, n] : counts) class_index.emplace(Lower(cls), 0);
  }
  int next = 0;
  for (auto& [name, index] : class_index) index = next++;
  return class_index;
}

}  // namespace

std::vector<uint32_t> OpenPlanCandidates(const PointCloud& labelled, const RoomContents& contents,
                                         const OpenPlanOptions& options) {
  std::vector<uint32_t> out;
  if (!options.enabled || contents.empty() || !labelled.has_labels()) return out;
  Require(labelled.labels.size() < size_t(std::numeric_limits<uint32_t>::max()), "open plan: too many points");
  const std::vector<int> class_of_label = ClassOfLabel(labelled, ContentClasses(contents));
  for (size_t i = 0; i < labelled.labels.size(); ++i) {
    const int32_t label = labelled.labels[i];
    if (label >= 0 && size_t(label) < class_of_label.size() && class_of_label[size_t(label)] >= 0)
      out.push_back(uint32_t(i));
  }
  return out;
}

namespace {

// log P(class | type) of the contents (smoothed) and the types a split may give its sides.
struct ContentsModel {
  std::vector<std::string> types;
  std::map<std::string, int> class_index;
  std::vector<std::vector<double>> log_p;  // type x class
  std::vector<size_t> open_types;          // indices into types
};

ContentsModel MakeContentsModel(const RoomContents& contents, const OpenPlanOptions& options) {
  ContentsModel m;
  for (const auto& [type, counts] : contents.expected_count) m.types.push_back(type);
  m.class_index = ContentClasses(contents);
  const size_t classes = m.class_index.size();
  for (const std::string& type : m.types) {
    std::vector<double> count(classes, options.smoothing);
    for (const auto& [cls, n] : contents.expected_count.at(type)) count[size_t(m.class_index.at(Lower(cls)))] += n;
    double total = 0;
    for (const double c : count) total += c;
    std::vector<double>& row = m.log_p.emplace_back(classes);
    for (size_t c = 0; c < classes; ++c) row[c] = std::log(count[c] / total);
  }
  for (const auto& name : options.types) {
    const auto it = std::find(m.types.begin(), m.types.end(), name);
    if (it != m.types.end()) m.open_types.push_back(size_t(it - m.types.begin()));
  }
  return m;
}

// The best line along `axis` through a gap between the region's objects
// (kept in `best` when its gain beats best.gain_nats): sides of at least the
// options' depth and area, one open-plan type each. `total[t]` is
// log P(all objects | t), `one` its maximum.
void BestSplitAlong(int axis, const std::vector<const Object*>& held, const RegionCells& rc, const GridSpec& spec,
                    const ContentsModel& model, const std::vector<double>& total, double one,
                    const OpenPlanOptions& options, OpenPlanSplit& best) {
  std::vector<const Object*> order = held;
  std::stable_sort(order.begin(), order.end(),
                   [axis](const Object* a, const Object* b) { return a->Centre(axis) < b->Centre(axis); });
  const size_t n = order.size();
  std::vector<double> suffix_low(n + 1, std::numeric_limits<double>::infinity());
  for (size_t i = n; i-- > 0;) suffix_low[i] = std::min(suffix_low[i + 1], order[i]->Low(axis));
  std::vector<double> below(model.types.size(), 0);
  double prefix_high = -std::numeric_limits<double>::infinity();
  const std::vector<size_t>& hist = axis == 0 ? rc.per_column : rc.per_row;
  const double region_low =
      (axis == 0 ? spec.origin_x : spec.origin_y) + (axis == 0 ? rc.min_x : rc.min_y) * spec.cell_m;
  const double region_high = region_low + double(hist.size()) * spec.cell_m;
  for (size_t k = 1; k < n; ++k) {
    for (size_t t = 0; t < model.types.size(); ++t) below[t] += model.log_p[t][size_t(order[k - 1]->cls)];
    prefix_high = std::max(prefix_high, order[k - 1]->High(axis));
    // The line runs through the gap between the two sides' objects.
    if (suffix_low[k] <= prefix_high) continue;
    const double line = 0.5 * (prefix_high + suffix_low[k]);
    if (line - region_low < options.min_part_width_m || region_high - line < options.min_part_width_m) continue;
    size_t cells_below = 0;
    for (size_t i = 0; i < hist.size(); ++i) {
      if (region_low + (double(i) + 0.5) * spec.cell_m < line) cells_below += hist[i];
    }
    if (double(cells_below) * spec.CellArea() < options.min_part_area_m2 ||
        double(rc.cells - cells_below) * spec.CellArea() < options.min_part_area_m2)
      continue;
    for (const size_t a : model.open_types) {
      for (const size_t b : model.open_types) {
        if (a == b) continue;
        const double gain = below[a] + (total[b] - below[b]) - one;
        if (gain <= best.gain_nats) continue;
        best.gain_nats = gain;
        best.axis = axis;
        best.line_m = line;
        best.type_a = model.types[a];
        best.type_b = model.types[b];
        best.objects_a = int(k);
        best.objects_b = int(n - k);
      }
    }
  }
}

// The best split of one region's objects over both axes (gain -inf: none).
OpenPlanSplit BestSplit(const std::vector<const Object*>& held, const RegionCells& rc, const GridSpec& spec,
                        const ContentsModel& model, const OpenPlanOptions& options) {
  // The best single type for all the region's objects.
  std::vector<double> total(model.types.size(), 0);
  for (const Object* o : held)
    for (size_t t = 0; t < model.types.size(); ++t) total[t] += model.log_p[t][size_t(o->cls)];
  const double one = *std::max_element(total.begin(), total.end());
  OpenPlanSplit best;
  best.gain_nats = -std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 2; ++axis) BestSplitAlong(axis, held, rc, spec, model, total, one, options, best);
  return best;
}

// Gives the cells of split.region on the far side of the line a new region
// with the region's score (split.new_region).
void ApplySplit(const RegionCells& rc, OpenPlanSplit& split, DetectedRegions& regions) {
  split.new_region = int(regions.scores.size()) + 1;
  regions.scores.push_back(regions.scores[size_t(split.region - 1)]);
  const GridSpec& spec = regions.labels.spec;
  for (int y = rc.min_y; y <= rc.max_y; ++y) {
    for (int x = rc.min_x; x <= rc.max_x; ++x) {
      if (regions.labels.at(x, y) != split.region) continue;
      const Vec2 c = spec.CellCenter(x, y);
      if ((split.axis == 0 ? c.x() : c.y()) >= split.line_m) regions.labels.at(x, y) = split.new_region;
    }
  }
}

}  // namespace

std::vector<OpenPlanSplit> SplitOpenPlanRegions(const std::vector<Eigen::Vector3f>& positions,
                                                const PointCloud& labelled, const FloorBand& band,
                                                const RoomContents& contents, const OpenPlanOptions& options,
                                                DetectedRegions& regions, const std::vector<uint32_t>* candidates) {
  options.Check();
  std::vector<OpenPlanSplit> splits;
  if (!options.enabled || contents.empty() || !labelled.has_labels() || regions.scores.empty()) return splits;
  Require(labelled.labels.size() == positions.size(), "open plan: one label per point");
  Require(!labelled.has_instances() || labelled.instances.size() == positions.size(),
          "open plan: one instance id per point");
  const ContentsModel model = MakeContentsModel(contents, options);
  if (model.open_types.size() < 2) return splits;
  std::vector<uint32_t> own;
  if (candidates == nullptr) {
    own = OpenPlanCandidates(labelled, contents, options);
    candidates = &own;
  }
  const std::vector<Object> objects = FindObjects(positions, labelled, *candidates, band,
                                                  ClassOfLabel(labelled, model.class_index), options, regions.labels);
  const std::vector<RegionCells> cells = CountRegionCells(regions.labels, int(regions.scores.size()));
  // Objects are sorted by region: one run of them per region.
  for (size_t begin = 0, end = 0; begin < objects.size(); begin = end) {
    const int region = objects[begin].region;
    std::vector<const Object*> held;
    for (end = begin; end < objects.size() && objects[end].region == region; ++end) held.push_back(&objects[end]);
    if (held.size() < 2) continue;
    const RegionCells& rc = cells[size_t(region)];
    OpenPlanSplit best = BestSplit(held, rc, regions.labels.spec, model, options);
    if (best.gain_nats < options.min_gain_nats) continue;
    if (!SidesAreWhole(regions.labels, region, rc, best.axis, best.line_m)) continue;
    best.region = region;
    ApplySplit(rc, best, regions);
    splits.push_back(best);
  }
  return splits;
}

}  // namespace openplace
