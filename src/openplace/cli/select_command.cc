#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/cli/commands.h"
#include "openplace/cli/shipped_data.h"
#include "openplace/io/room_types.h"
#include "openplace/select/query_json.h"
#include "openplace/select/score_lines.h"
#include "openplace/synth/catalogue.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace::cli {

namespace {

nlohmann::json QHatJson(double q) { return std::isfinite(q) ? nlohmann::json(q) : nlohmann::json(nullptr); }

}  // namespace

std::unique_ptr<Encoder> EncoderForMap(const BuildingMap& map, const std::filesystem::path& wordnet_dir,
                                       const std::string& model_override) {
  EncoderSpec spec{map.encoder.name, {}, wordnet_dir, EncoderCacheDir()};
  if (map.encoder.options.is_object()) spec.model = map.encoder.options.value("model", std::string());
  if (!model_override.empty()) spec.model = model_override;
  if (!model_override.empty()) spec = ResolveModel(spec);
  std::unique_ptr<Encoder> encoder = MakeEncoder(spec);
  if (encoder->Identity() != map.encoder.identity) {
    throw Error("the map was built with encoder " + map.encoder.identity + ", but the model at " + spec.model.string() +
                " is " + encoder->Identity() + " (other weights); give the model the map was built with");
  }
  return encoder;
}

Calibration CalibrationForMap(const BuildingMap& map, const std::optional<std::filesystem::path>& given,
                              std::string* path_out) {
  std::optional<std::filesystem::path> path = given;
  const std::string name = CalibrationName(map);
  if (!path) path = ShippedCalibration(name);
  if (!path) {
    throw Error("no calibration ships for " + name +
                " maps (give --calibration FILE, made by openplace calibrate, or use --method top1)");
  }
  Calibration calibration = ReadCalibration(*path);
  CheckCalibrationFits(calibration, map, path->string());
  if (path_out) *path_out = path->string();
  return calibration;
}

namespace {
// What the synthetic generator furnishes each room type with, weighted by
// how likely a room of the type is to hold it: the world knowledge that
// calibrate adds to the type prototypes.
TypeObjects CatalogueTypeObjects() {
  TypeObjects objects;
  for (const std::string& type : RoomTypes()) {
    for (const synth::FurnitureRule& rule : synth::FurnitureRules(type)) {
      objects[type].emplace_back(rule.category, rule.probability);
    }
  }
  return objects;
}
}  // namespace

int RunCalibrate(const CalibrateCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  options.calibration.Check();
  MapsWithTruth data = ReadMapsWithTruth(options.maps, options.truth);
  const std::vector<Instruction> instructions =
      SelectInstructions(ReadInstructions(options.instructions), options.instruction_split);
  const std::unique_ptr<Encoder> encoder = EncoderForMap(data.maps.front(), options.wordnet_dir);
  Calibration calibration = CalibrateMaps(data.maps, data.truths, instructions, *encoder, options.calibration);
  for (const auto& p : options.maps) calibration.sources.push_back(p.string());
  WriteCalibration(options.out, calibration);
  if (!flags.quiet) {
    out << "samples: " << calibration.calibration_samples << " calibration, " << calibration.validation_samples
        << " validation (" << calibration.validation_buildings << " of " << calibration.buildings << " buildings), "
        << calibration.skipped_samples << " skipped (no right room in the building)\n";
    const MethodCalibration& main = calibration.For(calibration.options.method);
    if (main.confidence > 0) {
      out << "thresholds at " << main.confidence * 100 << " % confidence for new instructions and "
          << "buildings (" << main.instruction_count << " instructions in " << main.building_count
          << " buildings calibrate)\n";
    } else {
      out << "thresholds: the plain conformal quantile\n";
    }
    out << "rooms typed from " << calibration.typing << "; scores " << ScoringModeName(calibration.scoring.mode)
        << ": direct scale " << calibration.scoring.direct_scale << ", type scale " << calibration.scoring.type_scale
        << ", instruction scale " << calibration.scoring.instruction_scale << "\n";
    for (const SetKind kind : {SetKind::kConservative, SetKind::kRandomized, SetKind::kTight}) {
      for (const Coverage coverage : {Coverage::kAny, Coverage::kAll}) {
        for (const ConformalMethod method : {ConformalMethod::kAcp, ConformalMethod::kRaps, ConformalMethod::kCp}) {
          if (kind != SetKind::kConservative && method == ConformalMethod::kCp) continue;  // the same as above
          const MethodCalibration& m = calibration.For(method, coverage, kind);
          const AlphaRow* star = m.Row(m.alpha_star);
          const AlphaRow* ten = m.Row(0.1);
          out << std::fixed << std::setprecision(3) << std::left << std::setw(5) << ConformalMethodName(method)
              << std::setw(4) << CoverageName(coverage) << std::setw(13)
              << (kind == SetKind::kConservative ? "" : SetKindName(kind)) << std::right << " alpha* " << m.alpha_star
              << ": validation coverage " << star->coverage << ", set size " << star->set_size << ", IoU " << star->iou
              << " | alpha 0.10: coverage " << ten->coverage << ", set size " << ten->set_size << "\n";
          out.unsetf(std::ios::floatfield);
        }
      }
    }
    out << "wrote " << options.out.string() << "\n";
  }
  return 0;
}

namespace {

// "LO,HI" with 0 < LO <= HI < 1.
std::pair<double, double> ParseRange(const std::string& text) {
  const size_t comma = text.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    size_t lo_used = 0, hi_used = 0;
    const std::string lo_text = text.substr(0, comma), hi_text = text.substr(comma + 1);
    const double lo = std::stod(lo_text, &lo_used);
    const double hi = std::stod(hi_text, &hi_used);
    if (lo_used != lo_text.size() || hi_used != hi_text.size()) throw std::invalid_argument("trailing characters");
    return {lo, hi};
  } catch (const std::exception&) {
    throw Error("calibrate: --alpha-range wants LO,HI (e.g. 0.05,0.3), not '" + text + "'");
  }
}

}  // namespace

Runner RegisterCalibrate(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<CalibrateCommandOptions>();
  auto method = std::make_shared<std::string>("acp");
  auto coverage = std::make_shared<std::string>("any");
  auto scoring = std::make_shared<std::string>("mixed");
  auto range = std::make_shared<std::string>("0.05,0.3");
  app.add_option("--maps", options->maps, "Map directories (openplace build)")->required()->expected(1, -1);
  app.add_option("--truth", options->truth, "truth.json per map, in the same order")->required()->expected(1, -1);
  app.add_option("--instructions", options->instructions, "Instruction bank: a .jsonl file or a directory of them")
      ->required();
  app.add_option("--instruction-split", options->instruction_split,
                 "all, or fit: every instruction but each file's every fourth (test keeps those for evaluation)")
      ->capture_default_str();
  app.add_option("--out", options->out, "calibration.json to write")->required();
  app.add_option("--method", *method, "Default method of the file for queries: acp, raps or cp (all are calibrated)")
      ->capture_default_str();
  app.add_option("--coverage", *coverage,
                 "Default coverage for queries: any (a right room in the set) or all (every one); both are calibrated")
      ->capture_default_str();
  app.add_option("--scoring", *scoring,
                 "Room scores: mixed (direct similarity and room types), direct (the paper's) or types")
      ->capture_default_str();
  app.add_option("--alpha-range", *range, "LO,HI: the error rates alpha* is chosen from")->capture_default_str();
  app.add_option("--val-fraction", options->calibration.val_fraction,
                 "Share of the buildings held out to fit the scores and choose alpha*")
      ->capture_default_str();
  app.add_option("--confidence", options->calibration.confidence,
                 "Confidence, 0.5 to 0.99, that each guarantee holds for new instructions and buildings: the "
                 "threshold's calibration coverage must reach 1 - alpha less its normal quantile times the standard "
                 "error counted by instruction and by building; 0: the plain conformal quantile")
      ->capture_default_str();
  app.add_option("--seed", options->calibration.seed, "Seed of the split (and of randomised APS)")
      ->capture_default_str();
  auto default_sets = std::make_shared<std::string>("tight");
  CLI::Option* sets =
      app.add_option(
             "--sets", *default_sets,
             "Default kind of ACP and RAPS set for queries: conservative, randomized or tight (all are calibrated)")
          ->capture_default_str()
          ->check(CLI::IsMember({"conservative", "randomized", "tight"}));
  app.add_flag_callback(
         "--randomized", [default_sets]() { *default_sets = "randomized"; }, "The same as --sets randomized")
      ->excludes(sets);
  auto no_bias = std::make_shared<bool>(false);
  app.add_flag("--no-fusion-bias", *no_bias,
               "Fuse shape and view evidence without a per-type bias (the calibration "
               "buildings' type frequencies do not enter room types)");
  auto no_overlap = std::make_shared<bool>(false);
  app.add_flag("--no-type-overlap", *no_overlap,
               "Do not fit the type overlap: a room then scores by its own type only, never as a type its home has "
               "no room of (the living room that is also the dining room)");
  app.add_option("--type-object-weight", options->calibration.type_object_weight,
                 "Weight of what rooms of each type hold (the furniture catalogue: \"stove\" for a kitchen) in the "
                 "type prototypes that instructions are typed against; 0: type names and instructions only")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--wordnet", options->wordnet_dir, "WordNet directory (lexical encoder)");
  return [options, method, coverage, scoring, range, no_bias, no_overlap, default_sets, &flags]() {
    CalibrateCommandOptions o = *options;
    o.calibration.sets = ParseSetKind(*default_sets);
    if (o.calibration.type_object_weight > 0) o.calibration.type_objects = CatalogueTypeObjects();
    o.calibration.method = ParseConformalMethod(*method);
    o.calibration.coverage = ParseCoverage(*coverage);
    o.calibration.scoring = ParseScoringMode(*scoring);
    o.calibration.fusion_bias = !*no_bias;
    o.calibration.type_overlap = !*no_overlap;
    std::tie(o.calibration.alpha_lo, o.calibration.alpha_hi) = ParseRange(*range);
    return RunCalibrate(o, flags, std::cout);
  };
}

int RunQuery(const QueryCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const QuietInfoLogs hide_information(flags.quiet);
  Require(options.instruction.find_first_not_of(" \t\r\n") != std::string::npos, "query: the instruction is empty");
  BuildingMap map = ReadMap(options.map);
  const std::unique_ptr<Encoder> encoder = EncoderForMap(map, options.wordnet_dir, options.model);
  std::optional<Calibration> calibration;
  std::string calibration_path;
  // The calibration also holds the fitted scores, so top-1 uses one when there is one.
  try {
    calibration = CalibrationForMap(map, options.calibration, &calibration_path);
  } catch (const Error&) {
    if (options.query.method != ConformalMethod::kTop1 || options.calibration) throw;
  }
  if (calibration) ApplyFusion(map, calibration->scoring.fusion);
  const QueryResult r = Query(map, *encoder, calibration ? &*calibration : nullptr, options.instruction, options.query);
  if (options.json) {
    out << QueryResultJson(r, calibration_path).dump() << "\n";
    return 0;
  }
  out << "\"" << r.instruction << "\": " << r.rooms.size() << " of " << r.all.size() << " rooms ("
      << ConformalMethodName(r.method);
  if (r.method != ConformalMethod::kTop1) out << ", " << CoverageName(r.coverage) << ", alpha " << r.alpha;
  out << ")\n";
  for (const auto& room : r.rooms) {
    out << "  room " << std::setw(3) << room.id << "  floor " << room.floor << "  " << std::left << std::setw(13)
        << (room.type.empty() ? "(unknown)" : room.type) << std::right << std::fixed << std::setprecision(3)
        << "  score " << room.score << std::setprecision(2) << "  centroid (" << room.centroid.x() << ", "
        << room.centroid.y() << ")  goal (" << room.goal.x() << ", " << room.goal.y() << ")\n";
    out.unsetf(std::ios::floatfield);
  }
  if (!flags.quiet) {
    out << r.guarantee << "\n";
    if (!r.instruction_types.empty()) {
      // How the instruction was read: the types above 5 %, at most four.
      out << "  read as:";
      for (size_t k = 0; k < r.instruction_types.size() && k < 4; ++k) {
        if (k > 0 && r.instruction_types[k].second < 0.05) break;
        out << (k ? ", " : " ") << r.instruction_types[k].first << " "
            << int(std::lround(100 * r.instruction_types[k].second)) << " %";
      }
      out << "\n";
    }
  }
  return 0;
}

std::function<std::optional<SetKind>()> AddSetKindFlags(CLI::App& app, const std::string& default_kind) {
  auto kind = std::make_shared<std::optional<SetKind>>();
  CLI::Option* randomized = app.add_flag_callback(
      "--randomized", [kind]() { *kind = SetKind::kRandomized; },
      "Randomised ACP and RAPS sets: smaller, with coverage exact rather than at least, and possibly empty "
      "(default: " +
          default_kind + ")");
  CLI::Option* conservative = app.add_flag_callback(
      "--conservative", [kind]() { *kind = SetKind::kConservative; },
      "Conservative ACP and RAPS sets (the paper's ACP): they keep the room that crosses the threshold, are never "
      "empty and hold a right room more often than promised");
  CLI::Option* tight = app.add_flag_callback(
      "--tight", [kind]() { *kind = SetKind::kTight; },
      "Tight ACP and RAPS sets (the shipped calibrations' default): the conservative sets' rule, calibrated with "
      "the score that rule tests, so they are smaller and never empty and still keep the promise");
  randomized->excludes(conservative)->excludes(tight);
  conservative->excludes(tight);
  return [kind]() { return *kind; };
}

Runner RegisterQuery(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<QueryCommandOptions>();
  auto method = std::make_shared<std::string>("acp");
  auto coverage = std::make_shared<std::string>("any");
  auto alpha = std::make_shared<std::string>();
  auto calibration = std::make_shared<std::string>();
  app.add_option("MAPDIR", options->map, "Map directory (openplace build)")->required()->check(CLI::ExistingDirectory);
  app.add_option("INSTRUCTION", options->instruction, "What the person asks, in their words")->required();
  app.add_option("--method", *method,
                 "acp (adaptive conformal set), raps (regularised), cp (plain conformal set) or top1")
      ->capture_default_str();
  app.add_option("--coverage", *coverage, "any: the set holds a right room; all: every right room")
      ->capture_default_str();
  app.add_option("--alpha", *alpha,
                 "Error rate: the set holds a right room with probability >= 1 - alpha "
                 "(default: the calibration's alpha*, at most 0.3; 'best': its unrestricted alpha*)");
  app.add_option("--calibration", *calibration,
                 "calibration.json (default: the one shipped for how the map was built)");
  app.add_option("--confidence", options->query.confidence,
                 "How sure the guarantee is to hold for new instructions and buildings, 0.5 to 0.99, or 0 for the "
                 "plain conformal quantile (default: the calibration's, 0.9 in the shipped ones)");
  app.add_option("--model", options->model,
                 "CLIP model directory or fetched repo id, instead of the one stored in the map");
  const auto set_kind = AddSetKindFlags(app, "conservative");
  app.add_option("--seed", options->query.seed, "Seed of the randomised set")->capture_default_str();
  app.add_option("--wordnet", options->wordnet_dir, "WordNet directory (lexical encoder)");
  app.add_flag("--json", options->json, "Print one JSON object");
  return [options, method, coverage, alpha, calibration, set_kind, &flags]() {
    QueryCommandOptions o = *options;
    o.query.sets = set_kind();
    o.query.method = ParseConformalMethod(*method);
    o.query.coverage = ParseCoverage(*coverage);
    if (*alpha == "best") {
      o.query.alpha_best = true;
    } else if (!alpha->empty()) {
      try {
        size_t used = 0;
        o.query.alpha = std::stod(*alpha, &used);
        if (used != alpha->size()) throw std::invalid_argument("trailing characters");
      } catch (const std::exception&) {
        throw Error("query: --alpha wants a number in (0, 1) or 'best', not '" + *alpha + "'");
      }
    }
    if (!calibration->empty()) o.calibration = *calibration;
    return RunQuery(o, flags, std::cout);
  };
}

namespace {}  // namespace

int RunConformal(const ConformalCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  Require(options.alpha > 0 && options.alpha < 1, "conformal: --alpha must be in (0, 1)");
  std::vector<double> cal_scores;
  size_t cal_n = 0;
  if (options.method != ConformalMethod::kTop1) {
    const auto cal = ReadScoreLines(options.calibration_scores, true);
    cal_n = cal.size();
    for (size_t i = 0; i < cal.size(); ++i) {
      const double u = UniformFromSeed(options.seed, i);
      cal_scores.push_back(
          Nonconformity(options.method, cal[i].scores, cal[i].truth, options.coverage, options.sets, u, options.raps));
    }
  }
  const double q_hat = options.method == ConformalMethod::kTop1 ? 0 : ConformalQuantile(cal_scores, options.alpha);
  const auto test = ReadScoreLines(options.test_scores, false);
  size_t with_truth = 0, covered = 0;
  double total_size = 0;
  for (size_t i = 0; i < test.size(); ++i) {
    const double u = UniformFromSeed(options.seed ^ 0x7E57, i);
    const auto set = PredictionSet(options.method, test[i].scores, q_hat, options.sets, u, options.raps);
    nlohmann::ordered_json j = {{"index", i}, {"set", set}, {"set_size", set.size()}};
    if (test[i].has_truth) {
      const bool c = Covers(set, test[i].truth, options.coverage);
      j["covered"] = c;
      ++with_truth;
      covered += c;
    }
    total_size += double(set.size());
    out << j.dump() << "\n";
  }
  nlohmann::ordered_json summary = {{"method", ConformalMethodName(options.method)},
                                    {"coverage_mode", CoverageName(options.coverage)},
                                    {"alpha", options.alpha},
                                    {"q_hat", QHatJson(q_hat)},
                                    {"calibration_samples", cal_n},
                                    {"test_samples", test.size()},
                                    {"mean_set_size", test.empty() ? 0.0 : total_size / double(test.size())}};
  if (with_truth > 0) summary["coverage"] = double(covered) / double(with_truth);
  if (!std::isfinite(q_hat))
    summary["note"] =
        "calibration set smaller than " + std::to_string(MinimumCalibrationSize(options.alpha)) + ": full sets";
  out << nlohmann::ordered_json{{"summary", summary}}.dump() << "\n";
  return 0;
}

Runner RegisterConformal(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<ConformalCommandOptions>();
  auto method = std::make_shared<std::string>("acp");
  auto coverage = std::make_shared<std::string>("all");
  app.add_option("--calibration-scores", options->calibration_scores,
                 "JSONL: {\"scores\": [...], \"truth\": [...]} per line")
      ->check(CLI::ExistingFile);
  app.add_option("--test-scores", options->test_scores, "JSONL: {\"scores\": [...]} per line, truth optional")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--alpha", options->alpha, "Error rate")->capture_default_str();
  app.add_option("--method", *method, "acp, raps, cp or top1")->capture_default_str();
  app.add_option("--lambda", options->raps.lambda, "RAPS: penalty per rank beyond --k-reg")->capture_default_str();
  app.add_option("--k-reg", options->raps.k_reg, "RAPS: ranks without penalty")->capture_default_str();
  app.add_option("--coverage", *coverage, "all or any")->capture_default_str();
  const auto set_kind = AddSetKindFlags(app, "conservative");
  app.add_option("--seed", options->seed, "Seed of u in randomised APS")->capture_default_str();
  return [options, method, coverage, set_kind, &flags]() {
    ConformalCommandOptions o = *options;
    o.sets = set_kind().value_or(SetKind::kConservative);
    o.method = ParseConformalMethod(*method);
    o.coverage = ParseCoverage(*coverage);
    if (o.method != ConformalMethod::kTop1)
      Require(!o.calibration_scores.empty(), "conformal: --calibration-scores is required for acp, raps and cp");
    return RunConformal(o, flags, std::cout);
  };
}

}  // namespace openplace::cli
