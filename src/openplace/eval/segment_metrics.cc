#include "openplace/eval/segment_metrics.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "openplace/eval/hungarian.h"
#include "openplace/io/png.h"
#include "openplace/segment/polygonize.h"
#include "openplace/segment/region_detector.h"
#include "openplace/util/error.h"

namespace openplace {

namespace {

// Areas, IoUs and best overlaps of every predicted and truth region (ids in ascending order).
struct Overlaps {
  std::vector<int> pids, tids;
  std::vector<double> pred_area, truth_area;                  // cells
  std::vector<std::vector<double>> iou;                       // [pred][truth]
  std::vector<double> best_overlap_pred, best_overlap_truth;  // cells
};

Overlaps MeasureOverlaps(const LabelGrid& pred, const LabelGrid& truth) {
  std::map<int, size_t> pred_area, truth_area;
  std::unordered_map<uint64_t, size_t> inter;
  for (size_t c = 0; c < pred.size(); ++c) {
    const int p = pred.data[c], t = truth.data[c];
    if (p) ++pred_area[p];
    if (t) ++truth_area[t];
    if (p && t) ++inter[(static_cast<uint64_t>(p) << 32) | static_cast<uint32_t>(t)];
  }
  Overlaps o;
  std::map<int, int> pindex, tindex;
  for (const auto& [id, a] : pred_area) {
    pindex[id] = static_cast<int>(o.pids.size());
    o.pids.push_back(id);
    o.pred_area.push_back(static_cast<double>(a));
  }
  for (const auto& [id, a] : truth_area) {
    tindex[id] = static_cast<int>(o.tids.size());
    o.tids.push_back(id);
    o.truth_area.push_back(static_cast<double>(a));
  }
  const size_t np = o.pids.size(), nt = o.tids.size();
  o.iou.assign(np, std::vector<double>(nt, 0.0));
  o.best_overlap_pred.assign(np, 0);
  o.best_overlap_truth.assign(nt, 0);
  for (const auto& [key, n] : inter) {
    const int p = static_cast<int>(key >> 32), t = static_cast<int>(key & 0xffffffffu);
    const int i = pindex[p], j = tindex[t];
    const double uni = static_cast<double>(pred_area[p] + truth_area[t] - n);
    o.iou[i][j] = n / uni;
    o.best_overlap_pred[i] = std::max<double>(o.best_overlap_pred[i], static_cast<double>(n));
    o.best_overlap_truth[j] = std::max<double>(o.best_overlap_truth[j], static_cast<double>(n));
  }
  return o;
}

// AP50: predictions by descending score, each greedily matched to the
// unmatched truth room of highest IoU >= 0.5; 101-point interpolated
// precision. Also the one-to-one matches at IoU >= 0.5 (IoU > 0.5 is unique
// on both sides; the greedy pass is that matching, independent of scores).
void AveragePrecision50(const Overlaps& o, const std::map<int, double>& scores, SegmentMetrics& m) {
  const size_t np = o.pids.size(), nt = o.tids.size();
  std::vector<int> order(np);
  for (size_t i = 0; i < np; ++i) order[i] = static_cast<int>(i);
  auto score_of = [&](int i) {
    const auto it = scores.find(o.pids[i]);
    return it == scores.end() ? 0.0 : it->second;
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score_of(a) > score_of(b); });
  std::vector<bool> taken(nt, false);
  std::vector<double> precision, recall;
  int tp = 0, fp = 0;
  for (int i : order) {
    int best = -1;
    double best_iou = 0.5 - 1e-12;
    for (size_t j = 0; j < nt; ++j) {
      if (!taken[j] && o.iou[i][j] >= best_iou) {
        best_iou = o.iou[i][j];
        best = static_cast<int>(j);
      }
    }
    if (best >= 0) {
      taken[best] = true;
      ++tp;
    } else {
      ++fp;
    }
    precision.push_back(static_cast<double>(tp) / (tp + fp));
    recall.push_back(nt ? static_cast<double>(tp) / nt : 0.0);
  }
  if (nt > 0) {
    double sum = 0;
    for (int k = 0; k <= 100; ++k) {
      const double r = k / 100.0;
      double p = 0;
      for (size_t i = 0; i < precision.size(); ++i) {
        if (recall[i] >= r - 1e-12) p = std::max(p, precision[i]);
      }
      sum += p;
    }
    m.ap50 = sum / 101.0;
  }
  m.matched50 = tp;
  m.precision50 = np ? static_cast<double>(tp) / np : 0.0;
  m.recall50 = nt ? static_cast<double>(tp) / nt : 0.0;
  m.f1_50 = (m.precision50 + m.recall50) > 0 ? 2 * m.precision50 * m.recall50 / (m.precision50 + m.recall50) : 0.0;
}

// mIoU: maximum-IoU assignment (Hungarian), mean over truth rooms.
double MeanMatchedIoU(const Overlaps& o) {
  const size_t np = o.pids.size(), nt = o.tids.size();
  if (nt == 0) return 0.0;
  std::vector<std::vector<double>> cost(nt, std::vector<double>(std::max<size_t>(np, 1), 0.0));
  for (size_t j = 0; j < nt; ++j)
    for (size_t i = 0; i < np; ++i) cost[j][i] = -o.iou[i][j];
  const std::vector<int> a = MinCostAssignment(cost);
  double sum = 0;
  for (size_t j = 0; j < nt; ++j) {
    if (a[j] >= 0 && static_cast<size_t>(a[j]) < np) sum += o.iou[a[j]][j];
  }
  return sum / nt;
}

}  // namespace

SegmentMetrics EvaluateLabels(const LabelGrid& pred, const LabelGrid& truth, const std::map<int, double>& scores) {
  Require(pred.spec.width == truth.spec.width && pred.spec.height == truth.spec.height,
          "prediction and truth rasters differ in size");
  const Overlaps o = MeasureOverlaps(pred, truth);
  const size_t np = o.pids.size(), nt = o.tids.size();
  SegmentMetrics m;
  m.predicted = static_cast<int>(np);
  m.truth = static_cast<int>(nt);
  AveragePrecision50(o, scores, m);
  m.miou = MeanMatchedIoU(o);
  // Bormann et al.: per segment, its largest overlap with one truth room over
  // its area (precision); per truth room, the largest overlap with one
  // segment over the room's area (recall).
  if (np > 0) {
    double s = 0;
    for (size_t i = 0; i < np; ++i) s += o.best_overlap_pred[i] / o.pred_area[i];
    m.area_precision = s / np;
  }
  if (nt > 0) {
    double s = 0;
    for (size_t j = 0; j < nt; ++j) s += o.best_overlap_truth[j] / o.truth_area[j];
    m.area_recall = s / nt;
  }
  return m;
}

SegmentMetrics MeanMetrics(const std::vector<SegmentMetrics>& items) {
  SegmentMetrics m;
  if (items.empty()) return m;
  for (const SegmentMetrics& x : items) {
    m.predicted += x.predicted;
    m.truth += x.truth;
    m.matched50 += x.matched50;
    m.ap50 += x.ap50;
    m.precision50 += x.precision50;
    m.recall50 += x.recall50;
    m.f1_50 += x.f1_50;
    m.miou += x.miou;
    m.area_precision += x.area_precision;
    m.area_recall += x.area_recall;
  }
  const double n = static_cast<double>(items.size());
  m.ap50 /= n;
  m.precision50 /= n;
  m.recall50 /= n;
  m.f1_50 /= n;
  m.miou /= n;
  m.area_precision /= n;
  m.area_recall /= n;
  return m;
}

LabelGrid RasterizeRooms(const BuildingLayout& layout, int floor, const GridSpec& spec) {
  LabelGrid grid(spec, 0);
  for (const RoomInfo& r : layout.rooms) {
    if (r.floor == floor) RasterizePolygon(r.polygon, r.id, grid);
  }
  return grid;
}

LabelGrid TruthFromSegmentationImage(const std::string& path, const GridSpec& spec, int min_pixels) {
  const Image8 image = ReadPngGray8(path);
  Require(image.width == spec.width && image.height == spec.height,
          path + ": ground-truth image is " + std::to_string(image.width) + " x " + std::to_string(image.height) +
              ", the prediction grid " + std::to_string(spec.width) + " x " + std::to_string(spec.height));
  Grid<uint8_t> mask(spec, 0);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) mask.at(x, y) = image.at(x, spec.height - 1 - y) > 250;
  LabelGrid comp;
  const int n = ConnectedComponents(mask, comp);
  std::vector<int> area(n + 1, 0);
  for (int id : comp.data) ++area[id];
  std::vector<int> relabel(n + 1, 0);
  int next = 0;
  for (int id = 1; id <= n; ++id) {
    if (area[id] >= min_pixels) relabel[id] = ++next;
  }
  for (int& id : comp.data) id = relabel[id];
  return comp;
}

LayoutEvaluation EvaluateLayouts(const BuildingLayout& pred, const BuildingLayout& truth) {
  LayoutEvaluation out;
  std::vector<SegmentMetrics> all;
  for (const FloorInfo& tf : truth.floors) {
    const FloorInfo* best = nullptr;
    for (const FloorInfo& pf : pred.floors) {
      if (!pf.grid) continue;
      if (best == nullptr || std::abs(pf.z_floor - tf.z_floor) < std::abs(best->z_floor - tf.z_floor)) best = &pf;
    }
    SegmentMetrics m;
    if (best != nullptr && std::abs(best->z_floor - tf.z_floor) < 1.0) {
      GridSpec spec;
      spec.origin_x = best->grid->origin_x;
      spec.origin_y = best->grid->origin_y;
      spec.cell_m = best->grid->cell_m;
      spec.width = best->grid->width;
      spec.height = best->grid->height;
      std::map<int, double> scores;
      for (const RoomInfo& r : pred.rooms) {
        if (r.floor == best->index) scores[r.id] = r.score.value_or(0.0);
      }
      m = EvaluateLabels(RasterizeRooms(pred, best->index, spec), RasterizeRooms(truth, tf.index, spec), scores);
    } else {
      for (const RoomInfo& r : truth.rooms) m.truth += r.floor == tf.index;
    }
    out.floors.emplace_back(tf.index, m);
    all.push_back(m);
  }
  out.overall = MeanMetrics(all);
  return out;
}

}  // namespace openplace
