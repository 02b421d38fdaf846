#pragma once
// PNG images through libpng: 8-bit grey, 8-bit RGB and 16-bit grey (label
// images). Row 0 is the top of the image.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "openplace/io/point_cloud.h"

namespace openplace {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> pixels;  // row-major, channels interleaved
  Image() = default;
  Image(int w, int h, int c, T fill = T{}) : width(w), height(h), channels(c), pixels(size_t(w) * h * c, fill) {}
  T& at(int x, int y, int c = 0) { return pixels[(size_t(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};
using Image8 = Image<uint8_t>;
using Image16 = Image<uint16_t>;

// A stable colour per id for pictures: hues a golden angle apart, each
// channel in [base, base + span].
Rgb8 DistinctColor(int id, int base, int span);

// Writes 1 (grey) or 3 (RGB) channel images atomically; throws FileError.
void WritePng(const std::filesystem::path& path, const Image8& image);
void WritePng(const std::filesystem::path& path, const Image16& image);  // 1 channel only

// Reads any PNG as 8-bit grey (colour converted by luminance, alpha dropped;
// 16-bit reduced to 8). Throws FileError; refuses images over max_pixels.
Image8 ReadPngGray8(const std::filesystem::path& path, uint64_t max_pixels = 400'000'000);
// Reads any PNG as 8-bit RGB (grey and palette expanded, alpha dropped, 16-bit reduced).
Image8 ReadPngRgb8(const std::filesystem::path& path, uint64_t max_pixels = 400'000'000);
// Reads a palette PNG as its palette indices (class rasters such as
// CubiCasa's), or an 8-bit grey PNG as it is; refuses colour PNGs.
Image8 ReadPngIndices(const std::filesystem::path& path, uint64_t max_pixels = 400'000'000);
// Reads a 16-bit (or 8-bit) single-channel PNG without any value change.
Image16 ReadPngGray16(const std::filesystem::path& path, uint64_t max_pixels = 400'000'000);

}  // namespace openplace
