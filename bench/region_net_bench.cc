// Speed and memory of the learned room detectors, printed as a markdown table.
//   openplace_region_net_bench [--model FILE] [--cells N] [--repeats R]
// Builds the maps of a synthetic floor, rescaled so that its grid is N x N
// cells (default 500: the size), and times, on the same maps in the
// same run: the geometric detector (the peer), the network's forward alone,
// the learned detector and the fused one. Peak resident memory is read from
// /proc/self/status after each; OPENBLAS_NUM_THREADS sets the sgemm threads.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "openplace/cli/shipped_data.h"
#include "openplace/segment/learned_detector.h"
#include "openplace/segment/segment.h"
#include "openplace/synth/synth.h"

using namespace openplace;

namespace {

double PeakRssMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0;
}

template <typename F>
double BestSeconds(int repeats, F&& f) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// The floor's maps resampled (nearest) onto an n x n grid of the same cell size.
FloorMaps Resized(const FloorMaps& m, int n) {
  FloorMaps out = m;
  out.spec.width = out.spec.height = n;
  auto resize = [&](const auto& g, auto& dst) {
    using T = typename std::decay_t<decltype(g.data)>::value_type;
    dst = Grid<T>(out.spec, T{});
    if (g.data.empty()) return;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) dst.at(x, y) = g.at(x * g.width() / n, y * g.height() / n);
  };
  resize(m.density, out.density);
  resize(m.border, out.border);
  resize(m.combined, out.combined);
  resize(m.footprint, out.footprint);
  resize(m.floor_seen, out.floor_seen);
  resize(m.lintel, out.lintel);
  resize(m.near_ceiling, out.near_ceiling);
  resize(m.kept_votes, out.kept_votes);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model;
  int cells = 500, repeats = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--model")
      model = argv[i + 1];
    else if (a == "--cells")
      cells = std::max(16, std::atoi(argv[i + 1]));
    else if (a == "--repeats")
      repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  if (model.empty()) {
    const auto shipped = cli::ShippedRegionNet();
    if (!shipped) {
      std::fprintf(stderr, "no region network: give --model FILE\n");
      return 1;
    }
    model = shipped->string();
  }
  synth::SynthOptions o;
  o.seed = 11;
  o.plan.rooms_per_floor = 24;
  o.sampling.target_points = 2000000;
  const synth::SynthResult scene = synth::Synthesize(o);
  const Segmentation seg = SegmentPointCloud(scene.cloud, SegmentOptions{});
  const FloorMaps maps = Resized(seg.floors.front().maps, cells);
  const double base_mb = PeakRssMb();
  auto net = std::make_shared<const RegionNet>(RegionNet::Load(model));
  const GeometricRegionDetector geometric;
  const LearnedRegionDetector learned(net);
  const FusedRegionDetector fused(net, GeometricDetectorOptions{});
  std::printf("floor of %d x %d cells at %.2f m; network %s (%zu parameters, widths", cells, cells, maps.spec.cell_m,
              model.c_str(), net->Parameters());
  for (const int w : net->Widths()) std::printf(" %d", w);
  std::printf("); best of %d\n\n| step | s | x geometric | peak RSS MB |\n|---|---|---|---|\n", repeats);
  const double t_geo = BestSeconds(repeats, [&] { geometric.Detect(maps); });
  std::printf("| geometric detector (peer) | %.3f | 1.00 | %.0f |\n", t_geo, PeakRssMb());
  const double t_fwd = BestSeconds(repeats, [&] { PredictCells(*net, maps); });
  std::printf("| network: input, forward, probabilities | %.3f | %.2f | %.0f |\n", t_fwd, t_fwd / t_geo, PeakRssMb());
  const double t_learned = BestSeconds(repeats, [&] { learned.Detect(maps); });
  std::printf("| learned detector | %.3f | %.2f | %.0f |\n", t_learned, t_learned / t_geo, PeakRssMb());
  const double t_fused = BestSeconds(repeats, [&] { fused.Detect(maps); });
  std::printf("| fused detector | %.3f | %.2f | %.0f |\n", t_fused, t_fused / t_geo, PeakRssMb());
  std::printf("\npeak RSS before the detectors (scene, maps): %.0f MB\n", base_mb);
  return 0;
}
