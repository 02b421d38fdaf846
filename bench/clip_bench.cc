// Native CLIP speed and memory (issue 6): loads a model directory, times the
// image tower and the text tower at batch 1 and 8, prints JSON for
// bench/clip_bench.py (which runs PyTorch on the same model in the same run).
//   openplace_clip_bench MODEL_DIR [--repeats N]
#include <cblas.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "openplace/encode/clip_model.h"
#include "openplace/util/random.h"

using namespace openplace;

static double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MODEL_DIR [--repeats N]\n", argv[0]);
    return 2;
  }
  int repeats = 3;
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--repeats") repeats = std::atoi(argv[i + 1]);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const ClipModel model = ClipModel::Load(argv[1]);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rss_after_load = PeakRssMb();
  const ClipConfig& c = model.config();
  Rng rng(1);
  std::vector<float> pixels(size_t(3) * c.image_size * c.image_size);
  for (float& p : pixels) p = float(rng.Normal());
  std::vector<int32_t> ids(size_t(c.context), 0);
  for (int i = 0; i < 12; ++i) ids[size_t(i)] = int32_t(rng.Index(size_t(c.vocab - 2)));
  ids[12] = c.vocab - 1;
  // Best of `repeats` of fn(), divided by the items it encodes.
  const auto time = [&](auto&& fn, int items) {
    fn();  // warm-up
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
      const auto s = std::chrono::steady_clock::now();
      fn();
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count());
    }
    return best / items;
  };
  const std::vector<std::vector<float>> images1(1, pixels), images8(8, pixels);
  const std::vector<std::vector<int32_t>> texts1(1, ids), texts8(8, ids);
  const double image1 = time([&] { model.EncodeImages(images1); }, 1);
  const double image8 = time([&] { model.EncodeImages(images8); }, 8);
  // The full-context pass (what PyTorch runs), and what the encoder runs: up to the end token.
  const double text1 = time([&] { model.EncodeTokenBatch(texts1, true); }, 1);
  const double text8 = time([&] { model.EncodeTokenBatch(texts8, true); }, 8);
  const double short1 = time([&] { model.EncodeTokenBatch(texts1); }, 1);
  const double short8 = time([&] { model.EncodeTokenBatch(texts8); }, 8);
  const double rss_towers = PeakRssMb();
  // sgemm peak on this machine: a 1024^3 product.
  const int n = 1024;
  std::vector<float> a(size_t(n) * n, 1.0f), b(size_t(n) * n, 1.0f), out(size_t(n) * n);
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1, a.data(), n, b.data(), n, 0, out.data(), n);
  const auto s = std::chrono::steady_clock::now();
  for (int r = 0; r < 5; ++r)
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1, a.data(), n, b.data(), n, 0, out.data(), n);
  const double sgemm_gflops =
      5 * 2.0 * n * n * n / std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count() / 1e9;
  const double rss_after_towers = rss_towers;  // every weight page touched by now
  std::printf(
      "{\"load_s\": %.3f, \"rss_after_load_mb\": %.1f, \"rss_after_towers_mb\": %.1f, \"image_s\": [%.5f, %.5f], "
      "\"text_s\": [%.5f, %.5f], \"text_to_end_s\": [%.5f, %.5f], \"end_token\": %d, \"sgemm_gflops\": %.1f, "
      "\"threads\": %d}\n",
      load_s, rss_after_load, rss_after_towers, image1, image8, text1, text8, short1, short8, 12, sgemm_gflops,
      openblas_get_num_threads());
  return 0;
}
