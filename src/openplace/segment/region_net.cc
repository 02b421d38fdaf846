#include "openplace/segment/region_net.h"

#include <cblas.h>

#include <algorithm>
#include <mutex>
#include <sstream>

#include "openplace/io/safetensors.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

// Floats of the im2col buffer per band of rows (16 MB): large enough for
// sgemm to run at speed, small enough for floors of any size.
constexpr size_t kColumnBudget = size_t(4) << 20;

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? " x " : "") << shape[i];
  return s.str();
}

// out = relu?(conv_kxk(in) + bias), "same" zero padding (k = 1 or 3).
FeatureMap Convolve(const FeatureMap& in, int cout, int kernel, const float* weight, const float* bias, bool relu) {
  const int h = in.height, w = in.width, cin = in.channels;
  FeatureMap out(cout, h, w);
  const size_t plane = size_t(h) * size_t(w);
  if (kernel == 1) {
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, cout, int(plane), cin, 1.0f, weight, cin, in.data.data(),
                int(plane), 0.0f, out.data.data(), int(plane));
  } else {
    const int k = cin * kernel * kernel, r = kernel / 2;
    const int band = int(std::clamp<size_t>(kColumnBudget / (size_t(k) * size_t(w)), 1, size_t(h)));
    std::vector<float> col(size_t(k) * size_t(band) * size_t(w));
    for (int y0 = 0; y0 < h; y0 += band) {
      const int rows = std::min(band, h - y0), n = rows * w;
      for (int ci = 0; ci < cin; ++ci) {
        const float* src = in.Plane(ci);
        for (int ky = 0; ky < kernel; ++ky) {
          for (int kx = 0; kx < kernel; ++kx) {
            float* dst = col.data() + size_t((ci * kernel + ky) * kernel + kx) * size_t(n);
            for (int yy = 0; yy < rows; ++yy) {
              const int sy = y0 + yy + ky - r;
              float* row = dst + size_t(yy) * size_t(w);
              if (sy < 0 || sy >= h) {
                std::fill(row, row + w, 0.0f);
                continue;
              }
              const float* srow = src + size_t(sy) * size_t(w);
              const int dx = kx - r, lo = std::max(0, -dx), hi = std::min(w, w - dx);
              std::fill(row, row + lo, 0.0f);
              std::copy(srow + lo + dx, srow + hi + dx, row + lo);
              std::fill(row + hi, row + w, 0.0f);
            }
          }
        }
      }
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, cout, n, k, 1.0f, weight, k, col.data(), n, 0.0f,
                  out.data.data() + size_t(y0) * size_t(w), int(plane));
    }
  }
  for (int c = 0; c < cout; ++c) {
    float* p = out.Plane(c);
    const float b = bias[c];
    if (relu) {
      for (size_t i = 0; i < plane; ++i) p[i] = std::max(p[i] + b, 0.0f);
    } else {
      for (size_t i = 0; i < plane; ++i) p[i] += b;
    }
  }
  return out;
}

FeatureMap MaxPool2(const FeatureMap& in) {
  FeatureMap out(in.channels, in.height / 2, in.width / 2);
  for (int c = 0; c < in.channels; ++c) {
    for (int y = 0; y < out.height; ++y) {
      for (int x = 0; x < out.width; ++x) {
        out.at(c, x, y) = std::max(std::max(in.at(c, 2 * x, 2 * y), in.at(c, 2 * x + 1, 2 * y)),
                                   std::max(in.at(c, 2 * x, 2 * y + 1), in.at(c, 2 * x + 1, 2 * y + 1)));
      }
    }
  }
  return out;
}

// [upsample2x_nearest(x), skip] along the channels (PyTorch's cat order).
FeatureMap UpsampleAndAppend(const FeatureMap& x, const FeatureMap& skip) {
  FeatureMap out(x.channels + skip.channels, skip.height, skip.width);
  for (int c = 0; c < x.channels; ++c) {
    for (int y = 0; y < skip.height; ++y) {
      for (int xx = 0; xx < skip.width; ++xx) out.at(c, xx, y) = x.at(c, xx / 2, y / 2);
    }
  }
  std::copy(skip.data.begin(), skip.data.end(), out.Plane(x.channels));
  return out;
}

}  // namespace

RegionNet RegionNet::Load(const std::filesystem::path& path) {
  const std::filesystem::path file =
      std::filesystem::is_directory(path) ? path / "model.safetensors" : std::filesystem::path(path);
  const SafeTensors st = SafeTensors::Open(file);
  RegionNet net;
  net.source_ = file.string();
  auto conv = [&](const std::string& name, int cin) {
    Conv c;
    const TensorView& w = st.Get(name + ".weight");
    if (w.shape.size() != 4 || w.shape[2] != w.shape[3] || (w.shape[2] != 3 && w.shape[2] != 1) ||
        (cin >= 0 && w.shape[1] != cin))
      throw FileError(file.string(), "tensor " + name + ".weight has shape " + ShapeText(w.shape) +
                                         (cin >= 0 ? "; expected cout x " + std::to_string(cin) + " x k x k" : ""));
    c.cout = int(w.shape[0]);
    c.cin = int(w.shape[1]);
    c.kernel = int(w.shape[2]);
    c.weight = w.ToFloat();
    c.bias = st.Get(name + ".bias", {w.shape[0]}).ToFloat();
    return c;
  };
  for (int l = 0; st.Find("down." + std::to_string(l) + ".conv0.weight") != nullptr; ++l) {
    const std::string p = "down." + std::to_string(l);
    Block b;
    b.first = conv(p + ".conv0", l == 0 ? -1 : net.down_.back().second.cout);
    b.second = conv(p + ".conv1", b.first.cout);
    net.down_.push_back(std::move(b));
  }
  if (net.down_.empty()) throw FileError(file.string(), "no tensor down.0.conv0.weight: not a region network");
  net.inputs_ = net.down_.front().first.cin;
  int channels = net.down_.back().second.cout;
  for (size_t j = 0; j + 1 < net.down_.size(); ++j) {
    const std::string p = "up." + std::to_string(j);
    Block b;
    b.first = conv(p + ".conv0", channels + net.down_[net.down_.size() - 2 - j].second.cout);
    b.second = conv(p + ".conv1", b.first.cout);
    channels = b.second.cout;
    net.up_.push_back(std::move(b));
  }
  net.head_ = conv("head", channels);
  if (net.head_.kernel != 1) throw FileError(file.string(), "the head must be a 1 x 1 convolution");
  for (const char* key : {"cell_m", "widths"}) {
    if (st.Metadata().contains(key) && !st.Metadata().at(key).is_string())
      throw FileError(file.string(), std::string("metadata ") + key + " is not a string");
  }
  if (st.Metadata().contains("cell_m")) {
    try {
      net.cell_m_ = std::stod(st.Metadata().at("cell_m").get<std::string>());
    } catch (const std::exception&) {
      throw FileError(file.string(), "metadata cell_m is not a number");
    }
    if (!(net.cell_m_ > 0.0 && net.cell_m_ <= 10.0)) throw FileError(file.string(), "metadata cell_m out of range");
  }
  if (st.Metadata().contains("widths")) {
    std::string widths;
    for (const int w : net.Widths()) widths += (widths.empty() ? "" : ",") + std::to_string(w);
    if (st.Metadata().at("widths").get<std::string>() != widths)
      throw FileError(file.string(), "metadata widths " + st.Metadata().at("widths").get<std::string>() +
                                         " do not match the tensors' " + widths);
  }
  return net;
}

std::vector<int> RegionNet::Widths() const {
  std::vector<int> w;
  for (const auto& b : down_) w.push_back(b.second.cout);
  return w;
}

size_t RegionNet::Parameters() const {
  size_t n = head_.weight.size() + head_.bias.size();
  for (const auto* blocks : {&down_, &up_}) {
    for (const auto& b : *blocks)
      n += b.first.weight.size() + b.first.bias.size() + b.second.weight.size() + b.second.bias.size();
  }
  return n;
}

namespace {
std::mutex blas_threads_mutex;
int blas_threads_users = 0;
int blas_threads_before = 1;
}  // namespace

SingleThreadedBlas::SingleThreadedBlas() {
  std::lock_guard<std::mutex> lock(blas_threads_mutex);
  if (blas_threads_users++ == 0) {
    blas_threads_before = openblas_get_num_threads();
    openblas_set_num_threads(1);
  }
}

SingleThreadedBlas::~SingleThreadedBlas() {
  std::lock_guard<std::mutex> lock(blas_threads_mutex);
  if (--blas_threads_users == 0) openblas_set_num_threads(blas_threads_before);
}

FeatureMap RegionNet::Forward(const FeatureMap& input) const {
  Require(input.channels == inputs_, "region network: the input has " + std::to_string(input.channels) +
                                         " channels, the network reads " + std::to_string(inputs_));
  const int m = Multiple();
  const int h = (input.height + m - 1) / m * m, w = (input.width + m - 1) / m * m;
  FeatureMap x(input.channels, h, w);
  for (int c = 0; c < input.channels; ++c) {
    for (int y = 0; y < input.height; ++y) {
      std::copy(input.Plane(c) + size_t(y) * size_t(input.width), input.Plane(c) + size_t(y + 1) * size_t(input.width),
                x.Plane(c) + size_t(y) * size_t(w));
    }
  }
  auto block = [](const FeatureMap& in, const Block& b) {
    const FeatureMap mid = Convolve(in, b.first.cout, b.first.kernel, b.first.weight.data(), b.first.bias.data(), true);
    return Convolve(mid, b.second.cout, b.second.kernel, b.second.weight.data(), b.second.bias.data(), true);
  };
  std::vector<FeatureMap> skips;
  for (size_t l = 0; l < down_.size(); ++l) {
    x = block(l == 0 ? x : MaxPool2(x), down_[l]);
    skips.push_back(x);
  }
  skips.pop_back();  // the deepest level is x itself
  for (size_t j = 0; j < up_.size(); ++j) {
    x = block(UpsampleAndAppend(x, skips.back()), up_[j]);
    skips.pop_back();
  }
  const FeatureMap logits = Convolve(x, head_.cout, 1, head_.weight.data(), head_.bias.data(), false);
  FeatureMap out(logits.channels, input.height, input.width);
  for (int c = 0; c < out.channels; ++c) {
    for (int y = 0; y < out.height; ++y) {
      std::copy(logits.Plane(c) + size_t(y) * size_t(w), logits.Plane(c) + size_t(y) * size_t(w) + size_t(out.width),
                out.Plane(c) + size_t(y) * size_t(out.width));
    }
  }
  return out;
}

}  // namespace openplace
