#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/io/png.h"
#include "openplace/segment/segment.h"
#include "openplace/util/error.h"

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

Runner RegisterEval(CLI::App& app, const GlobalFlags& flags) {
  app.require_subcommand(1);
  auto options = std::make_shared<EvalSegmentOptions>();
  CLI::App* seg = app.add_subcommand("segment", "Room segmentation metrics: AP50, P/R/F1@0.5, mIoU, area precision/recall");
  seg->add_option("--pred", options->pred, "rooms.json written by openplace segment")->required()->check(CLI::ExistingFile);
  seg->add_option("--truth", options->truth, "truth.json, or an ipa-style *_gt_segmentation.png")->required()->check(CLI::ExistingFile);
  seg->add_flag("--json", options->json_only, "Print only the JSON object");
  seg->fallthrough();
  return [options, &flags]() { return RunEvalSegment(*options, flags, std::cout); };
}

}  // namespace openplace::cli
