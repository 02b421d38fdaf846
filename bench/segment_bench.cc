// Segmentation benchmark (issue 3), printed as markdown tables.
//   openplace_segment_bench synthetic [--buildings N] [--verbose] [--scan-wall-gap M]
//       N seeded buildings (1-3 floors, 5-25 rooms per floor, furniture, doors,
//       open plans, scanner sampling with noise); border+density and the
//       density-only ablation.
//   openplace_segment_bench ipa [--data DIR] [--wall-gap M] [--gap-stub M] [--gap-thickness M] [--gap-side M]
//   [--gap-open M]
//       the ipa_room_segmentation maps (empty and _furnitures), ground truth
//       from the empty map's *_gt_segmentation.png; the flags override the
//       2D wall-gap closing (SegmentOptions::map_wall_gap_m, 0 = off, and the
//       detector's wall_gap_min_stub_m / wall_gap_max_thickness_m).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "openplace/eval/segment_metrics.h"
#include "openplace/io/occupancy_map.h"
#include "openplace/segment/segment.h"
#include "openplace/synth/synth.h"

namespace fs = std::filesystem;
using namespace openplace;

// ipa maps: free is grey >= 250, as (255 - 250) / 255 = 0.0196 < 0.02 <= (255 - 249) / 255.
constexpr double kIpaFreeThresh = 0.02;

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void Row(const char* name, const SegmentMetrics& m, double seconds) {
  std::printf("| %s | %d | %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f |\n", name, m.predicted, m.truth,
              m.ap50, m.precision50, m.recall50, m.f1_50, m.miou, m.area_precision, m.area_recall, seconds);
}

void Header(const char* first) {
  std::printf("| %s | pred | truth | AP50 | P@.5 | R@.5 | F1@.5 | mIoU | area P | area R | s |\n", first);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
}

int Synthetic(int buildings, bool verbose, const SegmentOptions& options) {
  std::vector<SegmentMetrics> with_border, density_only;
  double t_total = 0;
  if (verbose) Header("building");
  for (int b = 1; b <= buildings; ++b) {
    synth::SynthOptions o;
    o.seed = 1000 + b;
    o.plan.floors = 1 + b % 3;
    o.plan.rooms_per_floor = 5 + (b * 7) % 21;
    o.sampling.mode = synth::SamplingMode::kScanner;
    o.sampling.noise_m = 0.005;
    o.sampling.target_points = static_cast<uint64_t>(o.plan.floors * o.plan.rooms_per_floor) * 80000;
    const synth::SynthResult scene = synth::Synthesize(o);
    for (int variant = 0; variant < 2; ++variant) {
      SegmentOptions so = options;
      so.detector.use_border = variant == 0;
      const auto t0 = std::chrono::steady_clock::now();
      const Segmentation seg = SegmentPointCloud(scene.cloud, so);
      const double s = Seconds(t0);
      const LayoutEvaluation e = EvaluateLayouts(seg.layout, scene.truth);
      (variant == 0 ? with_border : density_only).push_back(e.overall);
      if (variant == 0) {
        t_total += s;
        if (verbose) {
          const std::string name = "seed " + std::to_string(o.seed) + " (" + std::to_string(o.plan.floors) + "x" +
                                   std::to_string(o.plan.rooms_per_floor) + ")";
          Row(name.c_str(), e.overall, s);
        }
      }
    }
  }
  std::printf("\n## Synthetic buildings: %d seeded buildings, scanner sampling, 80k points per room\n", buildings);
  Header("method");
  Row("density + border (Eq. 3)", MeanMetrics(with_border), t_total / buildings);
  Row("density only (ablation)", MeanMetrics(density_only), 0);
  return 0;
}

int Ipa(const fs::path& data, const SegmentOptions& options) {
  const fs::path dir = data / "test_maps";
  if (!fs::exists(dir)) {
    std::printf("ipa: %s not found; skipped\n", dir.string().c_str());
    return 0;
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    const std::string suffix = "_gt_segmentation.png";
    if (f.size() > suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
      names.push_back(f.substr(0, f.size() - suffix.size()));
    }
  }
  std::sort(names.begin(), names.end());
  for (const char* variant : {"", "_furnitures"}) {
    std::printf("\n## ipa maps%s (ground truth of the empty map)\n", *variant ? " with furniture" : " (empty)");
    Header("map");
    std::vector<SegmentMetrics> all;
    std::vector<double> times;
    for (const std::string& name : names) {
      const fs::path map_path = dir / (name + variant + ".png");
      if (!fs::exists(map_path)) continue;
      const auto t0 = std::chrono::steady_clock::now();
      OccupancyMap map = ReadOccupancyMap(map_path, 0.05);
      // The dataset's convention (PROVENANCE.md, as the package thresholds): grey >= 250 is free, the rest
      // (walls drawn in light grey on some maps, the unknown background) is not.
      map.free_thresh = kIpaFreeThresh;
      const Segmentation seg = SegmentOccupancyMap(map, options);
      const double s = Seconds(t0);
      const FloorSegmentation& floor = seg.floors[0];
      std::map<int, double> scores;
      for (const RoomInfo& r : seg.layout.rooms) scores[r.id] = r.score.value_or(0);
      const LabelGrid truth =
          TruthFromSegmentationImage((dir / (name + "_gt_segmentation.png")).string(), floor.rooms.spec);
      const SegmentMetrics m = EvaluateLabels(floor.rooms, truth, scores);
      all.push_back(m);
      times.push_back(s);
      Row(name.c_str(), m, s);
    }
    std::sort(times.begin(), times.end());
    const double median = times.empty() ? 0 : times[times.size() / 2];
    Row("**mean** (median s)", MeanMetrics(all), median);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: openplace_segment_bench synthetic [--buildings N] [--verbose] [--scan-wall-gap M] | ipa "
                 "[--data DIR] [--wall-gap M] [--gap-stub M] [--gap-thickness M] [--gap-side M] [--gap-open M]\n");
    return 2;
  }
  const std::string mode = argv[1];
  int buildings = 30;
  bool verbose = false;
  fs::path data = fs::path(OPENPLACE_SHARED_DIR) / "data" / "ipa_room_segmentation";
  SegmentOptions map_options;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--buildings" && i + 1 < argc)
      buildings = std::atoi(argv[++i]);
    else if (a == "--verbose")
      verbose = true;
    else if (a == "--data" && i + 1 < argc)
      data = argv[++i];
    else if (a == "--wall-gap" && i + 1 < argc)
      map_options.map_wall_gap_m = std::atof(argv[++i]);
    else if (a == "--scan-wall-gap" && i + 1 < argc)
      map_options.detector.wall_gap_max_m = std::atof(argv[++i]);
    else if (a == "--gap-stub" && i + 1 < argc)
      map_options.detector.wall_gap_min_stub_m = std::atof(argv[++i]);
    else if (a == "--gap-thickness" && i + 1 < argc)
      map_options.detector.wall_gap_max_thickness_m = std::atof(argv[++i]);
    else if (a == "--gap-side" && i + 1 < argc)
      map_options.detector.wall_gap_min_side_m = std::atof(argv[++i]);
    else if (a == "--gap-open" && i + 1 < argc)
      map_options.detector.wall_gap_open_m = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    if (mode == "synthetic") {
      map_options.Check();
      return Synthetic(buildings, verbose, map_options);
    }
    if (mode == "ipa") {
      map_options.Check();
      return Ipa(data, map_options);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
