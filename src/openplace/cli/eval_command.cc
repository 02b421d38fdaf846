#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include <cmath>
#include <fstream>
#include <map>
#include "openplace/cli/commands.h"
#include "openplace/eval/plot.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/io/png.h"
#include "openplace/segment/segment.h"
#include "openplace/select/set_metrics.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/random.h"

namespace openplace::cli {

nlohmann::ordered_json MetricsJson(const SegmentMetrics& m) {
  return {{"predicted", m.predicted},
          {"truth", m.truth},
          {"matched50", m.matched50},
          {"ap50", m.ap50},
          {"precision50", m.precision50},
          {"recall50", m.recall50},
          {"f1_50", m.f1_50},
          {"miou", m.miou},
          {"area_precision", m.area_precision},
          {"area_recall", m.area_recall}};
}

void PrintMetricsRow(std::ostream& out, const std::string& name, const SegmentMetrics& m) {
  out << std::left << std::setw(10) << name << std::right << std::fixed << std::setprecision(3) << std::setw(6)
      << m.predicted << std::setw(6) << m.truth << std::setw(8) << m.ap50 << std::setw(8) << m.precision50
      << std::setw(8) << m.recall50 << std::setw(8) << m.f1_50 << std::setw(8) << m.miou << std::setw(8)
      << m.area_precision << std::setw(8) << m.area_recall << "\n";
  out.unsetf(std::ios::floatfield);
}

int RunEvalSegment(const EvalSegmentOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const BuildingLayout pred = ReadLayout(options.pred);
  LayoutEvaluation eval;
  std::string ext = options.truth.extension().string();
  if (ext == ".png") {
    // An ipa-style ground-truth image, aligned with the prediction's floor 0.
    Require(!pred.floors.empty() && pred.floors[0].grid, options.pred.string() + ": no floor grid");
    const FloorGrid& g = *pred.floors[0].grid;
    GridSpec spec{g.origin_x, g.origin_y, g.cell_m, g.width, g.height};
    const Image16 image = ReadPngGray16(options.pred.parent_path() / g.label_image);
    const LabelGrid labels = ImageToLabels(image, spec);
    std::map<int, double> scores;
    for (const RoomInfo& r : pred.rooms) scores[r.id] = r.score.value_or(0.0);
    const SegmentMetrics m = EvaluateLabels(labels, TruthFromSegmentationImage(options.truth.string(), spec), scores);
    eval.floors.emplace_back(0, m);
    eval.overall = m;
  } else {
    eval = EvaluateLayouts(pred, ReadLayout(options.truth));
  }
  nlohmann::ordered_json j;
  j["pred"] = options.pred.string();
  j["truth"] = options.truth.string();
  nlohmann::ordered_json floors = nlohmann::ordered_json::array();
  for (const auto& [index, m] : eval.floors) {
    nlohmann::ordered_json f = MetricsJson(m);
    f["floor"] = index;
    floors.push_back(f);
  }
  j["floors"] = floors;
  j["overall"] = MetricsJson(eval.overall);
  out << j.dump(2) << "\n";
  if (!flags.quiet && !options.json_only) {
    out << "\nfloor      pred truth    AP50    P@.5    R@.5   F1@.5    mIoU  area-P  area-R\n";
    for (const auto& [index, m] : eval.floors) PrintMetricsRow(out, std::to_string(index), m);
    PrintMetricsRow(out, "overall", eval.overall);
  }
  return 0;
}

namespace {

std::vector<std::string> ParseTypes(const std::string& spec) {
  std::vector<std::string> types;
  std::string text = spec;
  if (std::filesystem::is_regular_file(spec)) {
    text = ReadFileToString(spec, 1 << 20);
    for (char& c : text) c = c == '\n' ? ',' : c;
  }
  std::string item;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == ',') {
      const auto b = item.find_first_not_of(" \t\r"), e = item.find_last_not_of(" \t\r");
      if (b != std::string::npos) types.push_back(item.substr(b, e - b + 1));
      item.clear();
    } else {
      item += text[i];
    }
  }
  Require(!types.empty(), "--types: no room types in '" + spec + "'");
  return types;
}

}  // namespace

nlohmann::ordered_json ClassifyJson(const ClassifyMetrics& m, const std::vector<std::string>& types) {
  nlohmann::ordered_json j = {
      {"rooms", m.rooms}, {"accuracy", m.accuracy}, {"precision", m.precision}, {"recall", m.recall}, {"f1", m.f1},
      {"mAP", m.map}};
  nlohmann::ordered_json per = nlohmann::ordered_json::array();
  for (const auto& t : m.per_type) {
    per.push_back({{"type", t.type},
                   {"support", t.support},
                   {"precision", t.precision},
                   {"recall", t.recall},
                   {"f1", t.f1},
                   {"ap", t.ap}});
  }
  j["per_type"] = per;
  j["types"] = types;
  j["confusion"] = m.confusion;
  return j;
}

int RunEvalClassify(const EvalClassifyOptions& options, const GlobalFlags& flags, std::ostream& out) {
  BuildingMap map = ReadMap(options.map);
  if (options.calibration) {
    const Calibration calibration = ReadCalibration(*options.calibration);
    CheckCalibrationFits(calibration, map, options.calibration->string());
    ApplyFusion(map, calibration.scoring.fusion);
  }
  const BuildingLayout truth = ReadLayout(options.truth);
  const std::vector<std::string> types = options.types.empty() ? map.posterior_types : ParseTypes(options.types);
  std::unique_ptr<Encoder> encoder;
  if (types != map.posterior_types && types != map.vocabulary.types) encoder = EncoderForMap(map, options.wordnet_dir);
  int matched = 0;
  const ClassifyMetrics m = EvaluateMapClassification(map, truth, types, encoder.get(), options.min_iou, &matched);
  int truth_rooms = 0;
  for (const auto& r : truth.rooms) truth_rooms += r.type.empty() ? 0 : 1;
  nlohmann::ordered_json j = ClassifyJson(m, types);
  j["map"] = options.map.string();
  j["truth"] = options.truth.string();
  j["truth_rooms"] = truth_rooms;
  j["matched_rooms"] = matched;
  out << j.dump(options.json_only ? -1 : 2) << "\n";
  if (!flags.quiet && !options.json_only) {
    out << "\n" << matched << " of " << truth_rooms << " truth rooms matched at IoU >= " << options.min_iou << "\n";
    out << std::left << std::setw(14) << "type" << std::right << std::setw(8) << "support" << std::setw(8) << "P"
        << std::setw(8) << "R" << std::setw(8) << "F1" << std::setw(8) << "AP"
        << "\n"
        << std::fixed << std::setprecision(3);
    for (const auto& t : m.per_type) {
      out << std::left << std::setw(14) << t.type << std::right << std::setw(8) << t.support << std::setw(8)
          << t.precision << std::setw(8) << t.recall << std::setw(8) << t.f1 << std::setw(8) << t.ap << "\n";
    }
    out << std::left << std::setw(14) << "weighted" << std::right << std::setw(8) << m.rooms << std::setw(8)
        << m.precision << std::setw(8) << m.recall << std::setw(8) << m.f1 << std::setw(8) << m.map
        << "  (last column: mAP)\n";
    out << "accuracy " << m.accuracy << "\n";
    out.unsetf(std::ios::floatfield);
    out << "confusion (rows truth, columns predicted, in the order above; last row: types outside the vocabulary)\n";
    for (const auto& row : m.confusion) {
      for (const int c : row) out << std::setw(4) << c;
      out << "\n";
    }
  }
  return 0;
}

namespace {

nlohmann::ordered_json StatsJson(const SetStats& m) {
  return {{"rmiou", m.rmiou},
          {"coverage", m.coverage},
          {"pooled_coverage", m.pooled_coverage},
          {"empty_share", m.empty_share},
          {"set_size", m.set_size},
          {"set_fraction", m.set_fraction}};
}

}  // namespace

namespace {

// Each calibrated method of one coverage, evaluated at its alpha* and at 0.1.
struct MethodResult {
  ConformalMethod method;
  const MethodCalibration* calibration;
  double alpha_star = 0;
  SetEvaluation at_star, at_ten;
  CoverageInterval star_interval, ten_interval;  // of the pooled coverage, over instructions
};

struct SelectRun {
  const SampleSet* set = nullptr;
  size_t instructions = 0;
  Coverage coverage = Coverage::kAny;
  SetKind sets = SetKind::kConservative;
  std::vector<MethodResult> methods;  // acp, raps, cp
  SetEvaluation top1, top1_any;
  CoverageInterval top1_interval;
};

SelectRun EvaluateMethods(const SampleSet& set, size_t instructions, const Calibration& calibration, Coverage coverage,
                          SetKind sets, const std::optional<double>& alpha) {
  SelectRun run{&set, instructions, coverage, sets, {}, {}, {}};
  for (const ConformalMethod method : {ConformalMethod::kAcp, ConformalMethod::kRaps, ConformalMethod::kCp}) {
    MethodResult r{method, &calibration.For(method, coverage, sets)};
    r.alpha_star = alpha.value_or(r.calibration->alpha_star);
    r.at_star = EvaluateSets(set, instructions, method, r.calibration->QHat(r.alpha_star), r.calibration->raps,
                             coverage, run.sets, 11);
    r.at_ten =
        EvaluateSets(set, instructions, method, r.calibration->QHat(0.1), r.calibration->raps, coverage, run.sets, 11);
    // Over instructions: the pairs of one instruction are not independent draws.
    r.star_interval = PooledCoverageInterval(r.at_star);
    r.ten_interval = PooledCoverageInterval(r.at_ten);
    run.methods.push_back(std::move(r));
  }
  run.top1 = EvaluateSets(set, instructions, ConformalMethod::kTop1, 0, {}, coverage, run.sets, 11);
  run.top1_any = EvaluateSets(set, instructions, ConformalMethod::kTop1, 0, {}, Coverage::kAny, run.sets, 11);
  run.top1_interval = PooledCoverageInterval(run.top1);
  return run;
}

// The alpha sweep (the paper's Fig. 6): alpha_sweep.csv and alpha_sweep.png in `dir`.
void WriteAlphaSweep(const SelectRun& run, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ostringstream csv;
  csv << "alpha";
  for (const MethodResult& r : run.methods) {
    const std::string n = ConformalMethodName(r.method);
    csv << "," << n << "_coverage," << n << "_set_size," << n << "_set_fraction," << n << "_rmiou";
  }
  csv << ",top1_coverage,top1_set_size,top1_rmiou\n";
  PlotSeries acp_cov{"ACP COVERAGE", {30, 90, 200}, false, {}}, cp_cov{"CP COVERAGE", {210, 60, 50}, false, {}};
  PlotSeries acp_iou{"ACP RMIOU", {30, 90, 200}, true, {}}, cp_iou{"CP RMIOU", {210, 60, 50}, true, {}};
  PlotSeries raps_cov{"RAPS COVERAGE", {140, 60, 170}, false, {}};
  PlotSeries top_iou{"TOP-1 RMIOU", {40, 150, 60}, true, {}}, ideal{"1 - ALPHA", {150, 150, 150}, false, {}};
  const SetStats& top1 = run.top1.mean;
  for (const AlphaRow& row : run.methods.front().calibration->table) {
    const double a = row.alpha;
    csv << a;
    for (const MethodResult& r : run.methods) {
      const SetEvaluation e = EvaluateSets(*run.set, run.instructions, r.method, r.calibration->QHat(a),
                                           r.calibration->raps, run.coverage, run.sets, 11);
      csv << "," << e.mean.coverage << "," << e.mean.set_size << "," << e.mean.set_fraction << "," << e.mean.rmiou;
      if (r.method == ConformalMethod::kAcp) {
        acp_cov.points.emplace_back(a, e.mean.coverage);
        acp_iou.points.emplace_back(a, e.mean.rmiou);
      } else if (r.method == ConformalMethod::kRaps) {
        raps_cov.points.emplace_back(a, e.mean.coverage);
      } else {
        cp_cov.points.emplace_back(a, e.mean.coverage);
        cp_iou.points.emplace_back(a, e.mean.rmiou);
      }
    }
    csv << "," << top1.coverage << "," << top1.set_size << "," << top1.rmiou << "\n";
    top_iou.points.emplace_back(a, top1.rmiou);
    ideal.points.emplace_back(a, 1 - a);
  }
  WriteFileAtomically(dir / "alpha_sweep.csv", csv.str());
  PlotSpec plot{"COVERAGE AND RMIOU VS ALPHA",
                "ALPHA",
                "COVERAGE / RMIOU",
                {ideal, acp_cov, raps_cov, cp_cov, acp_iou, cp_iou, top_iou}};
  WritePng(dir / "alpha_sweep.png", RenderLinePlot(plot));
}

// One JSON line per (instruction, building) pair: the room scores every set
// method works on and the rooms that fit, for analysing the sets offline. A
// score file of `openplace conformal` (docs/FORMATS.md, pairs.jsonl).
void WritePairs(const SampleSet& set, const std::vector<Instruction>& instructions, const MapsWithTruth& data,
                const std::vector<std::filesystem::path>& map_dirs, const std::filesystem::path& path) {
  std::ostringstream lines;
  for (const SelectionSample& s : set.samples) {
    const BuildingLayout& layout = data.maps[s.building].layout;
    nlohmann::ordered_json ids = nlohmann::ordered_json::array(), truth_ids = nlohmann::ordered_json::array();
    for (const RoomInfo& room : layout.rooms) ids.push_back(room.id);
    for (int r : s.truth) truth_ids.push_back(layout.rooms[size_t(r)].id);
    const nlohmann::ordered_json line = {{"scores", s.scores},
                                         {"truth", s.truth},
                                         {"instruction", instructions[size_t(s.instruction)].text},
                                         {"map", map_dirs[size_t(s.building)].string()},
                                         {"room_ids", ids},
                                         {"truth_ids", truth_ids}};
    lines << line.dump() << "\n";
  }
  WriteFileAtomically(path, lines.str());
}

nlohmann::ordered_json SelectJson(const SelectRun& run, const std::vector<Instruction>& instructions) {
  nlohmann::ordered_json j, mean, ten;
  for (const MethodResult& r : run.methods) {
    const std::string n = ConformalMethodName(r.method);
    j["alpha_" + n] = r.alpha_star;
    mean[n] = StatsJson(r.at_star.mean);
    ten[n] = StatsJson(r.at_ten.mean);
    mean[n]["pooled_coverage_interval"] = {r.star_interval.lo, r.star_interval.hi};
    ten[n]["pooled_coverage_interval"] = {r.ten_interval.lo, r.ten_interval.hi};
  }
  mean["top1"] = StatsJson(run.top1.mean);
  j["mean"] = mean;
  j["mean_at_alpha_0.1"] = ten;
  nlohmann::ordered_json per = nlohmann::ordered_json::array();
  for (size_t q = 0; q < run.instructions; ++q) {
    nlohmann::ordered_json item = {{"instruction", instructions[q].text},
                                   {"buildings", run.methods.front().at_star.samples[q]},
                                   {"skipped", run.set->skipped_per_instruction[q]}};
    for (const MethodResult& r : run.methods)
      item[ConformalMethodName(r.method)] = StatsJson(r.at_star.per_instruction[q]);
    item["top1"] = StatsJson(run.top1.per_instruction[q]);
    per.push_back(item);
  }
  j["per_instruction"] = per;
  return j;
}

void PrintSelectTable(const SelectRun& run, const std::vector<Instruction>& instructions, const std::string& scoring,
                      std::ostream& out) {
  const SetEvaluation& acp = run.methods[0].at_star;
  const SetEvaluation& cp = run.methods[2].at_star;
  out << std::fixed << std::setprecision(3);
  out << "instruction                                   n   ACP RmIoU  cov  size |  CP RmIoU  cov  size | top1 RmIoU  "
         "cov\n";
  for (size_t q = 0; q < run.instructions; ++q) {
    if (acp.samples[q] == 0) continue;
    std::string text = instructions[q].text.substr(0, 42);
    out << std::left << std::setw(44) << text << std::right << std::setw(3) << acp.samples[q] << "  " << std::setw(9)
        << acp.per_instruction[q].rmiou << std::setw(6) << acp.per_instruction[q].coverage << std::setw(6)
        << acp.per_instruction[q].set_size << " |" << std::setw(9) << cp.per_instruction[q].rmiou << std::setw(6)
        << cp.per_instruction[q].coverage << std::setw(6) << cp.per_instruction[q].set_size << " |" << std::setw(10)
        << run.top1.per_instruction[q].rmiou << std::setw(6) << run.top1.per_instruction[q].coverage << "\n";
  }
  const auto row = [&](const std::string& name, double alpha, const SetStats& m, const CoverageInterval& ci) {
    out << std::left << std::setw(22) << name << std::right << "alpha " << std::setw(5) << alpha << "  RmIoU "
        << m.rmiou << "  coverage " << m.coverage << " (pooled " << m.pooled_coverage << ", 95 % over instructions "
        << ci.lo << "-" << ci.hi << ")  set size " << m.set_size << " (" << 100 * m.set_fraction
        << " % of the rooms)\n";
  };
  out << "\nmean over " << std::count_if(acp.samples.begin(), acp.samples.end(), [](int n) { return n > 0; })
      << " instructions (" << run.set->samples.size() << " instruction-building pairs, " << run.set->skipped
      << " without a right room skipped), coverage " << CoverageName(run.coverage) << ", scores " << scoring << "\n";
  for (const MethodResult& r : run.methods)
    row(ConformalMethodName(r.method) + " at alpha*", r.alpha_star, r.at_star.mean, r.star_interval);
  row("top-1", 0, run.top1.mean, run.top1_interval);
  for (const MethodResult& r : run.methods)
    row(ConformalMethodName(r.method) + " at 0.1", 0.1, r.at_ten.mean, r.ten_interval);
  out << "top-1 is a right room: " << run.top1_any.mean.coverage << "\n";
  out.unsetf(std::ios::floatfield);
}

}  // namespace

int RunEvalSelect(const EvalSelectOptions& options, const GlobalFlags& flags, std::ostream& out) {
  MapsWithTruth data = ReadMapsWithTruth(options.maps, options.truth);
  const Calibration calibration = ReadCalibration(options.calibration);
  const std::unique_ptr<Encoder> encoder = EncoderForMap(data.maps.front(), options.wordnet_dir);
  for (auto& map : data.maps) {
    CheckCalibrationFits(calibration, map, options.calibration.string());
    ApplyFusion(map, calibration.scoring.fusion);
  }
  const std::vector<Instruction> instructions =
      SelectInstructions(ReadInstructions(options.instructions), options.instruction_split);
  SampleSet set = BuildSamples(data.Pointers(), data.truths, instructions, *encoder,
                               calibration.type_texts.rows.rows() > 0 ? &calibration.type_texts : nullptr);
  ScoreSamples(set, data.Pointers(), calibration.scoring);
  const Coverage coverage = options.coverage.value_or(calibration.options.coverage);
  const SetKind sets = options.sets.value_or(calibration.options.sets);
  const SelectRun run = EvaluateMethods(set, instructions.size(), calibration, coverage, sets, options.alpha);
  const std::filesystem::path dir = options.out.empty() ? std::filesystem::path("eval-select") : options.out;
  WriteAlphaSweep(run, dir);
  WritePairs(set, instructions, data, options.maps, dir / "pairs.jsonl");

  nlohmann::ordered_json j;
  j["maps"] = data.maps.size();
  j["instructions"] = instructions.size();
  j["samples"] = set.samples.size();
  j["skipped_no_true_room"] = set.skipped;
  j["coverage_mode"] = CoverageName(coverage);
  j["randomized"] = sets == SetKind::kRandomized;
  j["sets"] = SetKindName(sets);
  j["scoring"] = ScoringModeName(calibration.scoring.mode);
  j["top1_right_type"] = run.top1_any.mean.coverage;
  j.update(SelectJson(run, instructions));
  j["sweep_csv"] = (dir / "alpha_sweep.csv").string();
  j["sweep_png"] = (dir / "alpha_sweep.png").string();
  j["pairs_jsonl"] = (dir / "pairs.jsonl").string();
  if (options.json_only || flags.quiet) {
    out << j.dump() << "\n";
    return 0;
  }
  PrintSelectTable(run, instructions, ScoringModeName(calibration.scoring.mode), out);
  out << "wrote " << (dir / "alpha_sweep.csv").string() << ", " << (dir / "alpha_sweep.png").string() << " and "
      << (dir / "pairs.jsonl").string() << "\n";
  return 0;
}

Runner RegisterEval(CLI::App& app, const GlobalFlags& flags) {
  app.require_subcommand(1);
  auto options = std::make_shared<EvalSegmentOptions>();
  CLI::App* seg =
      app.add_subcommand("segment", "Room segmentation metrics: AP50, P/R/F1@0.5, mIoU, area precision/recall");
  seg->add_option("--pred", options->pred, "rooms.json written by openplace segment")
      ->required()
      ->check(CLI::ExistingFile);
  seg->add_option("--truth", options->truth, "truth.json, or an ipa-style *_gt_segmentation.png")
      ->required()
      ->check(CLI::ExistingFile);
  seg->add_flag("--json", options->json_only, "Print only the JSON object");
  seg->fallthrough();
  auto classify = std::make_shared<EvalClassifyOptions>();
  CLI::App* cls = app.add_subcommand("classify", "Room-type classification: P, R, weighted F1, mAP, confusion matrix");
  cls->add_option("--map", classify->map, "Map directory written by openplace build")
      ->required()
      ->check(CLI::ExistingDirectory);
  cls->add_option("--truth", classify->truth, "truth.json with room types")->required()->check(CLI::ExistingFile);
  cls->add_option("--types", classify->types,
                  "Vocabulary: comma-separated types or a file with one per line (default: the map's)");
  cls->add_option("--wordnet", classify->wordnet_dir, "WordNet directory (lexical encoder, other vocabularies)");
  auto classify_calibration = std::make_shared<std::string>();
  cls->add_option("--calibration", *classify_calibration,
                  "Fuse the type evidence as this calibration does (default: as built)")
      ->check(CLI::ExistingFile);
  cls->add_option("--min-iou", classify->min_iou, "IoU for a predicted room to match a truth room")
      ->capture_default_str();
  cls->add_flag("--json", classify->json_only, "Print only the JSON object");
  cls->fallthrough();
  auto select = std::make_shared<EvalSelectOptions>();
  auto select_alpha = std::make_shared<double>(0);
  CLI::App* sel = app.add_subcommand("select", "Room-set selection: RmIoU, coverage and set size of ACP, CP and top-1");
  sel->add_option("--maps", select->maps, "Map directories (held out from calibration)")->required()->expected(1, -1);
  sel->add_option("--truth", select->truth, "truth.json per map, same order")->required()->expected(1, -1);
  sel->add_option("--instructions", select->instructions, "Instruction bank (.jsonl file or directory)")->required();
  sel->add_option("--calibration", select->calibration, "calibration.json (openplace calibrate)")
      ->required()
      ->check(CLI::ExistingFile);
  sel->add_option("--alpha", *select_alpha, "Error rate for ACP, RAPS and CP (default: each method's alpha*)");
  auto select_coverage = std::make_shared<std::string>();
  sel->add_option("--coverage", *select_coverage, "any or all (default: the calibration's)");
  sel->add_option("--instruction-split", select->instruction_split,
                  "all, fit or test (every fourth instruction of each file)")
      ->capture_default_str();
  sel->add_option("--out", select->out,
                  "Directory for alpha_sweep.csv, alpha_sweep.png and pairs.jsonl (default eval-select)");
  sel->add_option("--wordnet", select->wordnet_dir, "WordNet directory (lexical encoder)");
  const auto select_set_kind = AddSetKindFlags(*sel, "the calibration's kind of set");
  sel->add_flag("--json", select->json_only, "Print only the JSON object");
  sel->fallthrough();
  return [options, classify, classify_calibration, cls, select, select_alpha, select_coverage, select_set_kind, sel,
          &flags]() {
    if (cls->parsed()) {
      EvalClassifyOptions o = *classify;
      if (!classify_calibration->empty()) o.calibration = *classify_calibration;
      return RunEvalClassify(o, flags, std::cout);
    }
    if (sel->parsed()) {
      EvalSelectOptions o = *select;
      if (*select_alpha != 0) o.alpha = *select_alpha;
      if (!select_coverage->empty()) o.coverage = ParseCoverage(*select_coverage);
      o.sets = select_set_kind();
      return RunEvalSelect(o, flags, std::cout);
    }
    return RunEvalSegment(*options, flags, std::cout);
  };
}

}  // namespace openplace::cli
