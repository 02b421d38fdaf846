// I/O benchmark helper, driven by bench/foundation_bench.py:
//   openplace_io_bench write FILE N   writes N random points (float xyz, uchar rgb) as binary PLY
//   openplace_io_bench read FILE [R]  reads FILE R times (default 3) and prints one JSON line:
//                                     best seconds, points, bytes of the points in memory, peak RSS
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "openplace/io/ply.h"
#include "openplace/util/random.h"

int main(int argc, char** argv) {
  using namespace openplace;
  if (argc >= 4 && std::string(argv[1]) == "write") {
    const size_t n = std::strtoull(argv[3], nullptr, 10);
    PointCloud cloud;
    cloud.positions.resize(n);
    cloud.colors.resize(n);
    Rng rng(1);
    for (size_t i = 0; i < n; ++i) {
      cloud.positions[i] =
          Eigen::Vector3f(static_cast<float>(rng.Uniform(0, 60)), static_cast<float>(rng.Uniform(0, 40)),
                          static_cast<float>(rng.Uniform(0, 6)));
      const uint64_t c = rng.Next();
      cloud.colors[i] = {static_cast<uint8_t>(c), static_cast<uint8_t>(c >> 8), static_cast<uint8_t>(c >> 16)};
    }
    WritePly(argv[2], cloud);
    return 0;
  }
  if (argc >= 3 && std::string(argv[1]) == "read") {
    const int repeats = argc >= 4 ? std::atoi(argv[3]) : 3;
    double best = 1e300;
    size_t points = 0, bytes = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const PointCloud cloud = ReadPly(argv[2]);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      best = std::min(best, s);
      points = cloud.size();
      bytes = cloud.MemoryBytes();
    }
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("{\"seconds\": %.6f, \"points\": %zu, \"points_bytes\": %zu, \"peak_rss_bytes\": %ld}\n", best, points,
                bytes, usage.ru_maxrss * 1024L);
    return 0;
  }
  std::fprintf(stderr, "usage: openplace_io_bench write FILE N | read FILE [REPEATS]\n");
  return 2;
}
