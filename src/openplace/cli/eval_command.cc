#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/io/png.h"
#include "openplace/segment/segment.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include <map>

namespace openplace::cli {

nlohmann::ordered_json MetricsJson(const SegmentMetrics& m) {
  return {{"predicted", m.predicted},          {"truth", m.truth},
          {"matched50", m.matched50},          {"ap50", m.ap50},
          {"precision50", m.precision50},      {"recall50", m.recall50},
          {"f1_50", m.f1_50},                  {"miou", m.miou},
          {"area_precision", m.area_precision}, {"area_recall", m.area_recall}};
}

void PrintMetricsRow(std::ostream& out, const std::string& name, const SegmentMetrics& m) {
  out << std::left << std::setw(10) << name << std::right << std::fixed << std::setprecision(3) << std::setw(6) << m.predicted
      << std::setw(6) << m.truth << std::setw(8) << m.ap50 << std::setw(8) << m.precision50 << std::setw(8) << m.recall50
      << std::setw(8) << m.f1_50 << std::setw(8) << m.miou << std::setw(8) << m.area_precision << std::setw(8)
      << m.area_recall << "\n";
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
  nlohmann::ordered_json j = {{"rooms", m.rooms}, {"accuracy", m.accuracy}, {"precision", m.precision},
                              {"recall", m.recall}, {"f1", m.f1}, {"map", m.map}};
  nlohmann::ordered_json per = nlohmann::ordered_json::array();
  for (const auto& t : m.per_type) {
    per.push_back({{"type", t.type}, {"support", t.support}, {"precision", t.precision}, {"recall", t.recall},
                   {"f1", t.f1}, {"ap", t.ap}});
  }
  j["per_type"] = per;
  j["types"] = types;
  j["confusion"] = m.confusion;
  return j;
}

int RunEvalClassify(const EvalClassifyOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const BuildingMap map = ReadMap(options.map);
  const BuildingLayout truth = ReadLayout(options.truth);
  const std::vector<std::string> types = options.types.empty() ? map.vocabulary.types : ParseTypes(options.types);
  std::unique_ptr<Encoder> encoder;
  if (types != map.vocabulary.types) encoder = MakeEncoder({map.encoder.name, {}, options.wordnet_dir});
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
        << std::setw(8) << "R" << std::setw(8) << "F1" << std::setw(8) << "AP" << "\n" << std::fixed << std::setprecision(3);
    for (const auto& t : m.per_type) {
      out << std::left << std::setw(14) << t.type << std::right << std::setw(8) << t.support << std::setw(8) << t.precision
          << std::setw(8) << t.recall << std::setw(8) << t.f1 << std::setw(8) << t.ap << "\n";
    }
    out << std::left << std::setw(14) << "weighted" << std::right << std::setw(8) << m.rooms << std::setw(8) << m.precision
        << std::setw(8) << m.recall << std::setw(8) << m.f1 << std::setw(8) << m.map << "  (last column: mAP)\n";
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

Runner RegisterEval(CLI::App& app, const GlobalFlags& flags) {
  app.require_subcommand(1);
  auto options = std::make_shared<EvalSegmentOptions>();
  CLI::App* seg = app.add_subcommand("segment", "Room segmentation metrics: AP50, P/R/F1@0.5, mIoU, area precision/recall");
  seg->add_option("--pred", options->pred, "rooms.json written by openplace segment")->required()->check(CLI::ExistingFile);
  seg->add_option("--truth", options->truth, "truth.json, or an ipa-style *_gt_segmentation.png")->required()->check(CLI::ExistingFile);
  seg->add_flag("--json", options->json_only, "Print only the JSON object");
  seg->fallthrough();
  auto classify = std::make_shared<EvalClassifyOptions>();
  CLI::App* cls = app.add_subcommand("classify", "Room-type classification: P, R, weighted F1, mAP, confusion matrix");
  cls->add_option("--map", classify->map, "Map directory written by openplace build")->required()->check(CLI::ExistingDirectory);
  cls->add_option("--truth", classify->truth, "truth.json with room types")->required()->check(CLI::ExistingFile);
  cls->add_option("--types", classify->types, "Vocabulary: comma-separated types or a file with one per line (default: the map's)");
  cls->add_option("--wordnet", classify->wordnet_dir, "WordNet directory (lexical encoder, other vocabularies)");
  cls->add_option("--min-iou", classify->min_iou, "IoU for a predicted room to match a truth room")->capture_default_str();
  cls->add_flag("--json", classify->json_only, "Print only the JSON object");
  cls->fallthrough();
  return [options, classify, cls, &flags]() {
    if (cls->parsed()) return RunEvalClassify(*classify, flags, std::cout);
    return RunEvalSegment(*options, flags, std::cout);
  };
}

}  // namespace openplace::cli
