// Where the time of `openplace segment` goes on one scan, printed as a
// markdown table: each stage run the way SegmentPointCloud and the CLI run
// it, timed on its own, median of the repeats.
//   openplace_segment_stages SCAN [--repeats R] [--detector auto|geometric|fused] [--out DIR]
// Stages: read, sensor-frame detection (and applying it), floors, the
// open-plan candidates, per floor the maps, the detector and the open-plan
// split (summed over the floors, one after the other), the whole
// SegmentPointCloud call (floors concurrently, SegmentOptions::threads), then
// WriteSegmentation (pictures included) into DIR (default: a temporary
// folder). Unlike the CLI it does not tune malloc (main.cc).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "openplace/cli/shipped_data.h"
#include "openplace/io/read.h"
#include "openplace/segment/learned_detector.h"
#include "openplace/segment/open_plan.h"
#include "openplace/segment/region_detector.h"
#include "openplace/segment/segment.h"
#include "openplace/segment/sensor_frame.h"

namespace fs = std::filesystem;
using namespace openplace;

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

std::unique_ptr<RegionDetector> Detector(const SegmentOptions& options) {
  if (options.detector_kind == DetectorKind::kGeometric || options.region_model.empty()) {
    return std::make_unique<GeometricRegionDetector>(options.detector);
  }
  auto net = std::make_shared<const RegionNet>(RegionNet::Load(options.region_model));
  return std::make_unique<FusedRegionDetector>(std::move(net), options.detector, options.learned);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCAN [--repeats R] [--detector auto|geometric|fused] [--out DIR]\n", argv[0]);
    return 2;
  }
  const fs::path scan = argv[1];
  int repeats = 5;
  std::string detector_name = "auto";
  fs::path out = fs::temp_directory_path() / "openplace_segment_stages";
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--repeats") repeats = std::max(1, std::atoi(argv[i + 1]));
    if (a == "--detector") detector_name = argv[i + 1];
    if (a == "--out") out = argv[i + 1];
  }
  SegmentOptions options;
  options.detector_kind = ParseDetectorKind(detector_name);
  cli::UseShippedRegionNet(options);
  cli::UseCatalogueRoomContents(options);
  const std::unique_ptr<RegionDetector> detector = Detector(options);

  std::map<std::string, std::vector<double>> seconds;
  std::vector<std::string> order;
  const auto add = [&](const std::string& stage, double s) {
    if (!seconds.count(stage)) order.push_back(stage);
    seconds[stage].push_back(s);
  };
  size_t points = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = Clock::now();
    PointCloud cloud = ReadPointCloud(scan, ReadOptions{});
    add("read", Since(t0));
    points = cloud.size();
    t0 = Clock::now();
    const SensorFrame frame = DetectSensorFrame(cloud, SensorFrameOptions{});
    add("sensor frame: detect", Since(t0));
    t0 = Clock::now();
    ApplySensorFrame(cloud, frame);
    add("sensor frame: apply", Since(t0));
    t0 = Clock::now();
    const FloorSplit split = SplitFloors(cloud, options.floors);
    add("floors", Since(t0));
    t0 = Clock::now();
    const std::vector<uint32_t> candidates = OpenPlanCandidates(cloud, options.room_contents, options.open_plan);
    add("open-plan candidates", Since(t0));
    double maps_s = 0, detect_s = 0, split_s = 0;
    for (const FloorBand& band : split.floors) {
      t0 = Clock::now();
      const FloorMaps maps = ComputeFloorMaps(cloud, band, options.maps);
      maps_s += Since(t0);
      t0 = Clock::now();
      DetectedRegions regions = detector->Detect(maps);
      detect_s += Since(t0);
      t0 = Clock::now();
      SplitOpenPlanRegions(cloud.positions, cloud, band, options.room_contents, options.open_plan, regions,
                           &candidates);
      split_s += Since(t0);
    }
    add("floor maps (all floors)", maps_s);
    add("detector " + detector->Name() + " (all floors)", detect_s);
    add("open-plan split (all floors)", split_s);
    t0 = Clock::now();
    const Segmentation seg = SegmentPointCloud(cloud, options, detector.get());
    add("SegmentPointCloud, whole", Since(t0));
    t0 = Clock::now();
    WriteSegmentation(out, seg);
    add("write rooms.json and pictures", Since(t0));
  }
  std::printf("## openplace segment stages: %s (%zu points, median of %d)\n\n", scan.string().c_str(), points, repeats);
  std::printf("| stage | seconds |\n|---|---|\n");
  for (const std::string& stage : order) std::printf("| %s | %.3f |\n", stage.c_str(), Median(seconds[stage]));
  return 0;
}
