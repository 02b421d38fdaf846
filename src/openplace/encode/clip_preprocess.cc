#include "openplace/encode/clip_preprocess.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "openplace/util/error.h"

namespace openplace {
namespace {

constexpr int kPrecisionBits = 32 - 8 - 2;  // Pillow's PRECISION_BITS for 8-bit images

double Bicubic(double x) {
  constexpr double a = -0.5;
  x = std::abs(x);
  if (x < 1.0) return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
  if (x < 2.0) return (((x - 5) * x + 8) * x - 4) * a;
  return 0;
}

struct Coefficients {
  std::vector<int> start, count;
  std::vector<int32_t> weights;  // count_max per output, fixed point
  int count_max = 0;
};

// Pillow's precompute_coeffs + normalize_coeffs_8bpc for one axis.
Coefficients Precompute(int in_size, int out_size) {
  const double scale = double(in_size) / out_size;
  const double filter_scale = std::max(scale, 1.0);
  const double support = 2.0 * filter_scale;
  Coefficients c;
  c.count_max = int(std::ceil(support)) * 2 + 1;
  c.start.resize(size_t(out_size));
  c.count.resize(size_t(out_size));
  c.weights.assign(size_t(out_size) * c.count_max, 0);
  std::vector<double> k(size_t(c.count_max));
  for (int xx = 0; xx < out_size; ++xx) {
    const double center = (xx + 0.5) * scale;
    const double ss = 1.0 / filter_scale;
    int xmin = int(center - support + 0.5);
    if (xmin < 0) xmin = 0;
    int xmax = int(center + support + 0.5);
    if (xmax > in_size) xmax = in_size;
    xmax -= xmin;
    double ww = 0;
    for (int x = 0; x < xmax; ++x) {
      const double w = Bicubic((x + xmin - center + 0.5) * ss);
      k[size_t(x)] = w;
      ww += w;
    }
    for (int x = 0; x < xmax; ++x) {
      const double w = ww != 0 ? k[size_t(x)] / ww : 0;
      c.weights[size_t(xx) * c.count_max + x] =
          int32_t(w < 0 ? w * (1 << kPrecisionBits) - 0.5 : w * (1 << kPrecisionBits) + 0.5);
    }
    c.start[size_t(xx)] = xmin;
    c.count[size_t(xx)] = xmax;
  }
  return c;
}

uint8_t Clip8(int64_t v) {
  v >>= kPrecisionBits;
  return uint8_t(std::clamp<int64_t>(v, 0, 255));
}

}  // namespace

Image8 ResizeBicubicLikePillow(const Image8& in, int width, int height) {
  Require(in.width > 0 && in.height > 0 && width > 0 && height > 0, "resize: empty image");
  const int ch = in.channels;
  Image8 horizontal = in;
  if (width != in.width) {
    const Coefficients c = Precompute(in.width, width);
    horizontal = Image8(width, in.height, ch);
    for (int y = 0; y < in.height; ++y) {
      for (int xx = 0; xx < width; ++xx) {
        const int32_t* k = c.weights.data() + size_t(xx) * c.count_max;
        for (int b = 0; b < ch; ++b) {
          int64_t ss = int64_t(1) << (kPrecisionBits - 1);
          for (int x = 0; x < c.count[size_t(xx)]; ++x) ss += int64_t(in.at(x + c.start[size_t(xx)], y, b)) * k[x];
          horizontal.at(xx, y, b) = Clip8(ss);
        }
      }
    }
  }
  if (height == horizontal.height) return horizontal;
  const Coefficients c = Precompute(horizontal.height, height);
  Image8 out(width, height, ch);
  for (int yy = 0; yy < height; ++yy) {
    const int32_t* k = c.weights.data() + size_t(yy) * c.count_max;
    for (int x = 0; x < width; ++x) {
      for (int b = 0; b < ch; ++b) {
        int64_t ss = int64_t(1) << (kPrecisionBits - 1);
        for (int y = 0; y < c.count[size_t(yy)]; ++y)
          ss += int64_t(horizontal.at(x, y + c.start[size_t(yy)], b)) * k[y];
        out.at(x, yy, b) = Clip8(ss);
      }
    }
  }
  return out;
}

std::vector<float> ClipPreprocess(const Image8& image, int size) {
  Require(image.channels == 1 || image.channels == 3, "clip: images must have 1 or 3 channels");
  const int w = image.width, h = image.height;
  const int nw = w <= h ? size : int(double(size) * w / h);
  const int nh = w <= h ? int(double(size) * h / w) : size;
  const Image8 resized = ResizeBicubicLikePillow(image, nw, nh);
  // torchvision CenterCrop: int(round((h - size) / 2)), Python rounding (half to even).
  const int left = int(std::nearbyint((nw - size) / 2.0)), top = int(std::nearbyint((nh - size) / 2.0));
  static constexpr float kMean[3] = {0.48145466f, 0.4578275f, 0.40821073f};
  static constexpr float kStd[3] = {0.26862954f, 0.26130258f, 0.27577711f};
  std::vector<float> out(size_t(3) * size * size, 0.0f);
  for (int c = 0; c < 3; ++c) {
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const int sx = x + left, sy = y + top;
        float v = 0;  // torchvision pads with zeros when the crop is larger than the image
        if (sx >= 0 && sy >= 0 && sx < nw && sy < nh) v = resized.at(sx, sy, resized.channels == 3 ? c : 0) / 255.0f;
        out[(size_t(c) * size + y) * size + x] = (v - kMean[c]) / kStd[c];
      }
    }
  }
  return out;
}

}  // namespace openplace
