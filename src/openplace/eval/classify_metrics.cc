#include "openplace/eval/classify_metrics.h"

#include "openplace/detect/room_shape.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "openplace/eval/hungarian.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/util/error.h"

namespace openplace {

std::vector<RoomMatch> MatchRooms(const BuildingLayout& pred, const BuildingLayout& truth, double min_iou,
                                  double cell_m) {
  Require(cell_m > 0, "match: cell size must be positive");
  std::vector<RoomMatch> matches;
  for (const FloorInfo& tf : truth.floors) {
    const FloorInfo* pf = nullptr;
    for (const FloorInfo& f : pred.floors) {
      if (pf == nullptr || std::abs(f.z_floor - tf.z_floor) < std::abs(pf->z_floor - tf.z_floor)) pf = &f;
    }
    if (pf == nullptr || std::abs(pf->z_floor - tf.z_floor) >= 1.0) continue;
    std::vector<const RoomInfo*> p_rooms, t_rooms;
    Box2 box{{1e300, 1e300}, {-1e300, -1e300}};
    for (const auto& r : pred.rooms) {
      if (r.floor != pf->index) continue;
      p_rooms.push_back(&r);
      for (const auto& v : r.polygon) box.min = box.min.cwiseMin(v), box.max = box.max.cwiseMax(v);
    }
    for (const auto& r : truth.rooms) {
      if (r.floor != tf.index) continue;
      t_rooms.push_back(&r);
      for (const auto& v : r.polygon) box.min = box.min.cwiseMin(v), box.max = box.max.cwiseMax(v);
    }
    if (p_rooms.empty() || t_rooms.empty()) continue;
    const GridSpec spec = GridSpec::Around(box, cell_m);
    Require(spec.size() < (size_t(1) << 30),
            "match: the floor is too large for a raster of " + std::to_string(cell_m) + " m");
    const LabelGrid p_grid = RasterizeRooms(pred, pf->index, spec), t_grid = RasterizeRooms(truth, tf.index, spec);
    std::map<int, size_t> p_index, t_index;
    for (size_t i = 0; i < p_rooms.size(); ++i) p_index[p_rooms[i]->id] = i;
    for (size_t i = 0; i < t_rooms.size(); ++i) t_index[t_rooms[i]->id] = i;
    std::vector<double> p_area(p_rooms.size(), 0), t_area(t_rooms.size(), 0);
    std::vector<std::vector<double>> inter(t_rooms.size(), std::vector<double>(p_rooms.size(), 0));
    for (size_t c = 0; c < spec.size(); ++c) {
      const auto pi = p_grid.data[c] ? p_index.find(p_grid.data[c]) : p_index.end();
      const auto ti = t_grid.data[c] ? t_index.find(t_grid.data[c]) : t_index.end();
      if (pi != p_index.end()) ++p_area[pi->second];
      if (ti != t_index.end()) ++t_area[ti->second];
      if (pi != p_index.end() && ti != t_index.end()) ++inter[ti->second][pi->second];
    }
    std::vector<std::vector<double>> cost(t_rooms.size(), std::vector<double>(p_rooms.size(), 0));
    for (size_t t = 0; t < t_rooms.size(); ++t) {
      for (size_t p = 0; p < p_rooms.size(); ++p) {
        const double uni = t_area[t] + p_area[p] - inter[t][p];
        cost[t][p] = uni > 0 ? -inter[t][p] / uni : 0;
      }
    }
    // Hungarian needs rows <= cols: transpose when there are more truth rooms.
    const bool transpose = t_rooms.size() > p_rooms.size();
    std::vector<std::vector<double>> c = cost;
    if (transpose) {
      c.assign(p_rooms.size(), std::vector<double>(t_rooms.size(), 0));
      for (size_t t = 0; t < t_rooms.size(); ++t) {
        for (size_t p = 0; p < p_rooms.size(); ++p) c[p][t] = cost[t][p];
      }
    }
    const std::vector<int> assignment = MinCostAssignment(c);
    for (size_t r = 0; r < assignment.size(); ++r) {
      if (assignment[r] < 0) continue;
      const size_t t = transpose ? size_t(assignment[r]) : r;
      const size_t p = transpose ? r : size_t(assignment[r]);
      const double iou = -cost[t][p];
      if (iou >= min_iou) matches.push_back({p_rooms[p]->id, t_rooms[t]->id, iou});
    }
  }
  return matches;
}

ClassifyMetrics EvaluateClassification(const std::vector<std::string>& types, const std::vector<ClassifyItem>& items) {
  ClassifyMetrics m;
  const size_t n_types = types.size();
  m.rooms = int(items.size());
  m.confusion.assign(n_types + 1, std::vector<int>(n_types, 0));
  std::map<std::string, size_t> index;
  for (size_t t = 0; t < n_types; ++t) index[types[t]] = t;
  std::vector<int> tp(n_types, 0), predicted(n_types, 0), support(n_types, 0);
  int correct = 0;
  for (const ClassifyItem& item : items) {
    Require(item.probabilities.size() == n_types, "classify: a room's probabilities do not match the vocabulary");
    Require(!item.truth_types.empty(), "classify: a matched room has no truth type");
    const size_t pred =
        size_t(std::max_element(item.probabilities.begin(), item.probabilities.end()) - item.probabilities.begin());
    bool hit = false;
    for (const auto& t : item.truth_types) hit = hit || t == types[pred];
    // The truth label of the room for P/R: the predicted type when it is one
    // of its types, else its primary type.
    const auto primary = index.find(hit ? types[pred] : item.truth_types.front());
    const size_t truth_row = primary == index.end() ? n_types : primary->second;
    ++m.confusion[truth_row][pred];
    ++predicted[pred];
    if (truth_row < n_types) ++support[truth_row];
    if (hit) {
      ++tp[pred];
      ++correct;
    }
  }
  m.accuracy = items.empty() ? 0 : double(correct) / double(items.size());
  int total_support = 0, ap_types = 0;
  for (size_t t = 0; t < n_types; ++t) {
    TypeMetrics tm;
    tm.type = types[t];
    tm.support = support[t];
    tm.precision = predicted[t] ? double(tp[t]) / predicted[t] : 0;
    tm.recall = support[t] ? double(tp[t]) / support[t] : 0;
    tm.f1 = tm.precision + tm.recall > 0 ? 2 * tm.precision * tm.recall / (tm.precision + tm.recall) : 0;
    // AP: rooms ranked by the type's probability (ties by input order),
    // precision averaged at each room that has the type.
    std::vector<size_t> order(items.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return items[a].probabilities[t] > items[b].probabilities[t]; });
    int positives = 0, seen = 0;
    double sum = 0;
    for (const size_t i : order) {
      ++seen;
      const auto& tt = items[i].truth_types;
      if (std::find(tt.begin(), tt.end(), types[t]) != tt.end()) {
        ++positives;
        sum += double(positives) / seen;
      }
    }
    tm.ap = positives ? sum / positives : 0;
    if (positives) {
      m.map += tm.ap;
      ++ap_types;
    }
    m.precision += tm.precision * support[t];
    m.recall += tm.recall * support[t];
    m.f1 += tm.f1 * support[t];
    total_support += support[t];
    m.per_type.push_back(tm);
  }
  if (total_support > 0) {
    m.precision /= total_support;
    m.recall /= total_support;
    m.f1 /= total_support;
  }
  if (ap_types > 0) m.map /= ap_types;
  return m;
}

std::vector<ClassifyItem> MapClassificationItems(const BuildingMap& map, const BuildingLayout& truth,
                                                 const std::vector<std::string>& types, const Encoder* encoder,
                                                 double min_iou) {
  // Probabilities over `types`: the stored ones when the vocabulary is the
  // map's, else recomputed from the stored embeddings with the encoder.
  std::vector<std::vector<double>> probabilities(map.rooms.size());
  if (types == map.posterior_types) {
    for (size_t i = 0; i < map.rooms.size(); ++i) probabilities[i] = map.rooms[i].type_probabilities;
  } else if (types == map.vocabulary.types && !map.rooms.empty() && !map.rooms.front().view_probabilities.empty()) {
    for (size_t i = 0; i < map.rooms.size(); ++i) probabilities[i] = map.rooms[i].view_probabilities;
  } else {
    Require(encoder != nullptr, "classify: another vocabulary needs the map's encoder");
    Require(encoder->Identity() == map.encoder.identity,
            "classify: the map was built with encoder " + map.encoder.identity + ", not " + encoder->Identity());
    const EmbeddingMatrix type_embeddings =
        EncodeTypes(*encoder, {types, map.vocabulary.templates}, TypeEmbeddingUse::kViews);
    std::vector<const RoomEmbedding*> rooms;
    for (const MapRoom& room : map.rooms) rooms.push_back(&room.embedding);
    const auto typing = TypeRooms(rooms, type_embeddings, map.encoder.logit_scale, map.aggregation, map.center_types);
    for (size_t i = 0; i < map.rooms.size(); ++i) probabilities[i] = typing[i].probabilities;
  }
  std::map<int, size_t> pred_index;
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) pred_index[map.layout.rooms[i].id] = i;
  std::vector<ClassifyItem> items;
  const auto matches = MatchRooms(map.layout, truth, min_iou);
  for (const RoomMatch& m : matches) {
    const RoomInfo* t = truth.FindRoom(m.truth_id);
    ClassifyItem item;
    item.truth_types = t->types.empty() ? std::vector<std::string>{t->type} : t->types;
    if (item.truth_types.empty() || item.truth_types.front().empty()) continue;
    // With an "other" type, truth types outside the vocabulary are "other" (balconies, stairs).
    if (std::find(types.begin(), types.end(), "other") != types.end()) {
      for (auto& type : item.truth_types) type = ShapePriorType(type);
    }
    item.probabilities = probabilities[pred_index.at(m.pred_id)];
    items.push_back(std::move(item));
  }
  return items;
}

ClassifyMetrics EvaluateMapClassification(const BuildingMap& map, const BuildingLayout& truth,
                                          const std::vector<std::string>& types, const Encoder* encoder, double min_iou,
                                          int* matched) {
  const std::vector<ClassifyItem> items = MapClassificationItems(map, truth, types, encoder, min_iou);
  if (matched) *matched = int(items.size());
  return EvaluateClassification(types, items);
}

}  // namespace openplace
