#include "openplace/select/calibration.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/encode/lookup.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/io/layout.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace {

using json = nlohmann::json;

std::vector<std::vector<std::string>> RoomTruthTypes(const BuildingMap& map, const BuildingLayout& truth) {
  std::vector<std::vector<std::string>> types(map.layout.rooms.size());
  std::map<int, size_t> index;
  for (size_t i = 0; i < map.layout.rooms.size(); ++i) index[map.layout.rooms[i].id] = i;
  for (const RoomMatch& m : MatchRooms(map.layout, truth, 0.5)) {
    const RoomInfo* t = truth.FindRoom(m.truth_id);
    types[index.at(m.pred_id)] = t->types.empty() ? std::vector<std::string>{t->type} : t->types;
  }
  return types;
}

MapsWithTruth ReadMapsWithTruth(const std::vector<std::filesystem::path>& maps,
                                const std::vector<std::filesystem::path>& truth) {
  Require(!maps.empty(), "give at least one map directory");
  Require(maps.size() == truth.size(), "give one truth file per map (" + std::to_string(maps.size()) + " maps, " +
                                           std::to_string(truth.size()) + " truth files)");
  MapsWithTruth out;
  for (size_t i = 0; i < maps.size(); ++i) {
    out.maps.push_back(ReadMap(maps[i]));
    if (out.maps.back().source.empty()) out.maps.back().source = maps[i].string();
    out.truths.push_back(ReadLayout(truth[i]));
  }
  return out;
}

std::vector<const BuildingMap*> MapsWithTruth::Pointers() const {
  std::vector<const BuildingMap*> ptrs;
  for (const auto& m : maps) ptrs.push_back(&m);
  return ptrs;
}

std::vector<double> RoomScoresForText(const BuildingMap& map, const Eigen::VectorXf& text) {
  return RoomScores(RoomSimilarities(map, text), map.encoder.logit_scale);
}

SampleSet BuildSamples(const std::vector<const BuildingMap*>& maps, const std::vector<BuildingLayout>& truths,
                       const std::vector<Instruction>& instructions, const Encoder& encoder) {
  Require(maps.size() == truths.size(), "calibrate: give one truth file per map (" + std::to_string(maps.size()) +
                                            " maps, " + std::to_string(truths.size()) + " truth files)");
  std::vector<std::string> texts;
  for (const auto& i : instructions) texts.push_back(i.text);
  const EmbeddingMatrix embedded = encoder.EncodeTexts(texts);
  SampleSet set;
  set.skipped_per_instruction.assign(instructions.size(), 0);
  for (size_t b = 0; b < maps.size(); ++b) {
    const BuildingMap& map = *maps[b];
    Require(map.encoder.identity == encoder.Identity(),
            "calibrate: map " + map.source + " was built with encoder " + map.encoder.identity + ", not " + encoder.Identity());
    const auto types = RoomTruthTypes(map, truths[b]);
    for (size_t q = 0; q < instructions.size(); ++q) {
      SelectionSample sample;
      sample.instruction = int(q);
      sample.building = int(b);
      for (size_t r = 0; r < types.size(); ++r) {
        for (const auto& t : types[r]) {
          const auto& wanted = instructions[q].room_types;
          if (std::find(wanted.begin(), wanted.end(), t) != wanted.end()) {
            sample.truth.push_back(int(r));
            break;
          }
        }
      }
      if (sample.truth.empty()) {
        ++set.skipped;
        ++set.skipped_per_instruction[q];
        continue;
      }
      sample.scores = RoomScoresForText(map, embedded.row(Eigen::Index(q)).transpose());
      set.samples.push_back(std::move(sample));
    }
  }
  return set;
}

void CalibrationOptions::Check() const {
  Require(val_fraction > 0 && val_fraction < 1, "calibrate: --val-fraction must be in (0, 1)");
  Require(alpha_min > 0 && alpha_max < 1 && alpha_min <= alpha_max && alpha_step > 0,
          "calibrate: the alpha grid must lie in (0, 1)");
  Require(method != ConformalMethod::kTop1, "calibrate: top-1 needs no calibration (use --method acp or cp)");
}

const AlphaRow* MethodCalibration::Row(double alpha) const {
  const AlphaRow* best = nullptr;
  for (const auto& row : table) {
    if (best == nullptr || std::abs(row.alpha - alpha) < std::abs(best->alpha - alpha)) best = &row;
  }
  return best;
}

const MethodCalibration& Calibration::For(ConformalMethod method) const {
  Require(method != ConformalMethod::kTop1, "calibration: top-1 is not calibrated");
  return method == ConformalMethod::kAcp ? acp : cp;
}

namespace {

// u of randomised APS for a sample: fixed by the seed and the sample's place.
double SampleU(uint64_t seed, size_t index) {
  uint64_t s = DeriveSeed(seed, index + 0x5A17);
  return double(SplitMix64(s) >> 11) * 0x1.0p-53;
}

MethodCalibration CalibrateMethod(ConformalMethod method, const std::vector<const SelectionSample*>& cal,
                                  const std::vector<const SelectionSample*>& val, const std::vector<size_t>& val_index,
                                  const CalibrationOptions& o) {
  MethodCalibration m;
  for (size_t i = 0; i < cal.size(); ++i) {
    m.scores.push_back(Nonconformity(method, cal[i]->scores, cal[i]->truth, o.coverage, o.randomized,
                                     SampleU(o.seed, i)));
  }
  std::sort(m.scores.begin(), m.scores.end());
  double best_iou = -1;
  const int steps = int(std::floor((o.alpha_max - o.alpha_min) / o.alpha_step + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    AlphaRow row;
    row.alpha = std::round((o.alpha_min + s * o.alpha_step) * 1e6) / 1e6;
    row.q_hat = m.QHat(row.alpha);
    for (size_t i = 0; i < val.size(); ++i) {
      const auto set = PredictionSet(method, val[i]->scores, row.q_hat, o.randomized, SampleU(o.seed ^ 0xFACE, val_index[i]));
      row.coverage += Covers(set, val[i]->truth, o.coverage) ? 1 : 0;
      row.set_size += double(set.size());
      row.iou += SetIoU(set, val[i]->truth);
    }
    if (!val.empty()) {
      row.coverage /= double(val.size());
      row.set_size /= double(val.size());
      row.iou /= double(val.size());
    }
    // Eq. (9): alpha* maximises the validation IoU (the first of equals).
    if (row.iou > best_iou + 1e-12) {
      best_iou = row.iou;
      m.alpha_star = row.alpha;
    }
    m.table.push_back(row);
  }
  return m;
}

json Number(double v) { return std::isfinite(v) ? json(std::round(v * 1e9) / 1e9) : json(nullptr); }
double FromNumber(const json& j) { return j.is_null() ? kInfiniteQuantile : j.get<double>(); }

json MethodJson(const MethodCalibration& m) {
  json table = json::array();
  for (const auto& r : m.table) {
    table.push_back({{"alpha", r.alpha}, {"q_hat", Number(r.q_hat)}, {"val_coverage", Number(r.coverage)},
                     {"val_set_size", Number(r.set_size)}, {"val_iou", Number(r.iou)}});
  }
  json scores = json::array();
  for (const double s : m.scores) scores.push_back(Number(s));
  return {{"alpha_star", m.alpha_star}, {"q_hat_at_alpha_star", Number(m.QHat(m.alpha_star))}, {"table", table},
          {"calibration_scores", scores}};
}

MethodCalibration MethodFromJson(const json& j) {
  MethodCalibration m;
  m.alpha_star = j.at("alpha_star").get<double>();
  for (const auto& r : j.at("table")) {
    m.table.push_back({r.at("alpha").get<double>(), FromNumber(r.at("q_hat")), FromNumber(r.at("val_coverage")),
                       FromNumber(r.at("val_set_size")), FromNumber(r.at("val_iou"))});
  }
  for (const auto& s : j.at("calibration_scores")) m.scores.push_back(FromNumber(s));
  std::sort(m.scores.begin(), m.scores.end());
  return m;
}

}  // namespace

Calibration Calibrate(const SampleSet& samples, const EncoderRecord& encoder, const CalibrationOptions& options) {
  options.Check();
  Calibration c;
  c.encoder = encoder;
  c.options = options;
  c.skipped_samples = samples.skipped;
  c.instructions = int(samples.skipped_per_instruction.size());
  int buildings = 0;
  for (const auto& s : samples.samples) buildings = std::max(buildings, s.building + 1);
  c.buildings = buildings;
  // A random split of the samples (seeded): calibration and validation are disjoint.
  std::vector<size_t> order(samples.samples.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  Rng rng(options.seed);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
  const size_t n_val = size_t(std::floor(options.val_fraction * double(order.size())));
  std::vector<const SelectionSample*> cal, val;
  std::vector<size_t> val_index;
  for (size_t k = 0; k < order.size(); ++k) {
    if (k < n_val) {
      val.push_back(&samples.samples[order[k]]);
      val_index.push_back(order[k]);
    } else {
      cal.push_back(&samples.samples[order[k]]);
    }
  }
  c.calibration_samples = int(cal.size());
  c.validation_samples = int(val.size());
  c.acp = CalibrateMethod(ConformalMethod::kAcp, cal, val, val_index, options);
  c.cp = CalibrateMethod(ConformalMethod::kCp, cal, val, val_index, options);
  return c;
}

void WriteCalibration(const std::filesystem::path& path, const Calibration& c) {
  const json doc = {{"format", "openplace-calibration"},
                    {"format_version", 1},
                    {"encoder", {{"name", c.encoder.name}, {"identity", c.encoder.identity}, {"dimension", c.encoder.dimension},
                                 {"logit_scale", c.encoder.logit_scale}, {"options", c.encoder.options}}},
                    {"method", ConformalMethodName(c.options.method)},
                    {"coverage", CoverageName(c.options.coverage)},
                    {"randomized", c.options.randomized},
                    {"seed", c.options.seed},
                    {"val_fraction", c.options.val_fraction},
                    {"samples", {{"calibration", c.calibration_samples}, {"validation", c.validation_samples},
                                 {"skipped_no_true_room", c.skipped_samples}, {"buildings", c.buildings},
                                 {"instructions", c.instructions}}},
                    {"alpha_star", c.For(c.options.method).alpha_star},
                    {"q_hat_at_alpha_star", Number(c.For(c.options.method).QHat(c.For(c.options.method).alpha_star))},
                    {"acp", MethodJson(c.acp)},
                    {"cp", MethodJson(c.cp)},
                    {"sources", c.sources}};
  WriteFileAtomically(path, doc.dump(1) + "\n");
}

Calibration ReadCalibration(const std::filesystem::path& path) {
  Calibration c;
  try {
    const json doc = json::parse(ReadFileToString(path, size_t(1) << 28));
    if (doc.value("format", "") != "openplace-calibration") throw Error("not an openplace calibration file");
    const json& enc = doc.at("encoder");
    c.encoder = {enc.value("name", ""), enc.at("identity").get<std::string>(), enc.value("dimension", 0),
                 enc.value("logit_scale", 1.0), enc.value("options", json::object())};
    c.options.method = ParseConformalMethod(doc.at("method").get<std::string>());
    c.options.coverage = ParseCoverage(doc.at("coverage").get<std::string>());
    c.options.randomized = doc.value("randomized", false);
    c.options.seed = doc.value("seed", uint64_t(1));
    c.options.val_fraction = doc.value("val_fraction", 0.3);
    const json& s = doc.at("samples");
    c.calibration_samples = s.at("calibration").get<int>();
    c.validation_samples = s.at("validation").get<int>();
    c.skipped_samples = s.value("skipped_no_true_room", 0);
    c.buildings = s.value("buildings", 0);
    c.instructions = s.value("instructions", 0);
    c.acp = MethodFromJson(doc.at("acp"));
    c.cp = MethodFromJson(doc.at("cp"));
    c.sources = doc.value("sources", std::vector<std::string>{});
    if (int(c.acp.scores.size()) != c.calibration_samples || int(c.cp.scores.size()) != c.calibration_samples) {
      throw Error("the calibration scores do not match the sample count");
    }
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(path.string(), std::string("bad calibration file: ") + e.what());
  }
  return c;
}

std::optional<std::filesystem::path> ShippedCalibration(const std::string& encoder_name) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* dir = std::getenv("OPENPLACE_DATA_DIR"); dir != nullptr && *dir) roots.emplace_back(dir);
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    roots.push_back(exe.parent_path() / "data");
    roots.push_back(exe.parent_path().parent_path() / "data");
    roots.push_back(exe.parent_path().parent_path() / "share" / "openplace");
  }
#ifdef OPENPLACE_SOURCE_DATA_DIR
  roots.emplace_back(OPENPLACE_SOURCE_DATA_DIR);
#endif
  for (const auto& root : roots) {
    const fs::path candidate = root / "calibration" / (encoder_name + ".json");
    if (fs::exists(candidate)) return candidate;
  }
  return std::nullopt;
}

void QueryOptions::Check() const {
  if (alpha) Require(*alpha > 0 && *alpha < 1, "query: --alpha must be in (0, 1)");
}

QueryResult QueryEmbedded(const BuildingMap& map, const Calibration* calibration, const std::string& instruction,
                          const Eigen::VectorXf& text, const QueryOptions& options) {
  options.Check();
  QueryResult result;
  result.instruction = instruction;
  result.method = options.method;
  std::vector<double> scores = RoomScoresForText(map, text);
  result.informative = text.squaredNorm() > 0;
  bool any_room = false;
  for (const MapRoom& room : map.rooms) any_room = any_room || room.embedding.informative();
  result.informative = result.informative && any_room;
  if (options.method == ConformalMethod::kTop1) {
    result.alpha = options.alpha.value_or(0);
    result.q_hat = 0;
  } else {
    Require(calibration != nullptr, "query: --method " + ConformalMethodName(options.method) + " needs a calibration file");
    const MethodCalibration& m = calibration->For(options.method);
    result.alpha = options.alpha.value_or(m.alpha_star);
    result.q_hat = m.QHat(result.alpha);
    result.calibration_samples = calibration->calibration_samples;
  }
  uint64_t state = DeriveSeed(options.seed, std::hash<std::string>{}(instruction));
  const double u = double(SplitMix64(state) >> 11) * 0x1.0p-53;
  const std::vector<int> set = PredictionSet(options.method, scores, result.q_hat, options.randomized, u);
  const auto room = [&](size_t i) {
    const RoomInfo& info = map.layout.rooms[i];
    return SelectedRoom{info.id, info.floor, info.type, scores[i], Centroid(info.polygon), map.rooms[i].goal};
  };
  for (const int i : set) result.rooms.push_back(room(size_t(i)));
  for (size_t i = 0; i < scores.size(); ++i) result.all.push_back(room(i));
  std::ostringstream g;
  g.precision(3);
  if (options.method == ConformalMethod::kTop1) {
    g << "top-1: the single best-scored room, with no coverage guarantee";
  } else if (!std::isfinite(result.q_hat)) {
    g << "the calibration set (" << result.calibration_samples << " samples) is too small for alpha = " << result.alpha
      << " (it needs at least " << MinimumCalibrationSize(result.alpha) << "): the full set of " << scores.size()
      << " rooms is returned";
  } else {
    const std::string what = calibration->options.coverage == Coverage::kAll ? "every room" : "at least one room";
    g << "with probability at least " << 100 * (1 - result.alpha) << "% this set holds " << what
      << " that fits the instruction (" << ConformalMethodName(options.method) << ", alpha = " << result.alpha
      << ", calibrated on " << result.calibration_samples << " instruction-building pairs like this one)";
    if (!options.alpha && result.alpha >= 0.5) {
      g << "; alpha* = " << result.alpha << " is the error rate whose sets best matched the right rooms on "
        << "validation data (Eq. 9), so this set is a best guess more than a guarantee: pass --alpha 0.1 for one";
    }
  }
  if (!result.informative) g << "; note: the encoder could read nothing in the instruction or the map, so the scores are uniform";
  result.guarantee = g.str();
  return result;
}

QueryResult Query(const BuildingMap& map, const Encoder& encoder, const Calibration* calibration,
                  const std::string& instruction, const QueryOptions& options) {
  Require(instruction.find_first_not_of(" \t\r\n") != std::string::npos, "query: the instruction is empty");
  Require(map.encoder.identity == encoder.Identity(),
          "query: the map was built with encoder " + map.encoder.identity + ", this encoder is " + encoder.Identity());
  if (calibration != nullptr && calibration->encoder.identity != encoder.Identity()) {
    throw Error("query: the calibration was made with encoder " + calibration->encoder.identity + ", not " +
                encoder.Identity() + "; run openplace calibrate for this encoder");
  }
  const EmbeddingMatrix text = encoder.EncodeTexts({instruction});
  return QueryEmbedded(map, calibration, instruction, text.row(0).transpose(), options);
}

}  // namespace openplace
