#pragma once
// The network of the learned room detector (docs/SEGMENTATION.md, section 3b,
// "Learned detectors"): a small U-Net over a floor's maps that gives, per cell, logits
// of four classes (outside, interior, boundary, door opening). It is trained
// by tools/train_region_net.py and read from a safetensors file with batch
// norm already folded into the convolutions:
//   down.<l>.conv<0|1>.{weight,bias}  level l = 0..L: two 3 x 3 convolutions
//                                     (ReLU), a 2 x 2 max pool before each level but the first;
//   up.<j>.conv<0|1>.{weight,bias}    j = 0..L-1: nearest 2x upsampling, the
//                                     skip of level L-1-j appended as channels, two 3 x 3 convolutions;
//   head.{weight,bias}                a 1 x 1 convolution to the classes.
// The level widths come from the shapes; metadata "widths" is checked against
// them. Inference is im2col and OpenBLAS sgemm, in bands of rows so that the
// column buffer stays small on large floors: what the CLIP towers use too,
// with no other dependency (docs/SEGMENTATION.md says why not OpenCV's dnn).
#include <filesystem>
#include <string>
#include <vector>

namespace openplace {

// Planar float maps: plane c, row y (row 0 = the lowest y, as Grid), column x.
struct FeatureMap {
  int channels = 0, height = 0, width = 0;
  std::vector<float> data;

  FeatureMap() = default;
  FeatureMap(int c, int h, int w) : channels(c), height(h), width(w), data(size_t(c) * size_t(h) * size_t(w), 0.0f) {}
  float* Plane(int c) { return data.data() + size_t(c) * size_t(height) * size_t(width); }
  const float* Plane(int c) const { return data.data() + size_t(c) * size_t(height) * size_t(width); }
  float& at(int c, int x, int y) { return Plane(c)[size_t(y) * size_t(width) + size_t(x)]; }
  float at(int c, int x, int y) const { return Plane(c)[size_t(y) * size_t(width) + size_t(x)]; }
};

class RegionNet {
 public:
  // A .safetensors file, or a directory holding model.safetensors. Throws
  // FileError naming the file and the tensor that is missing or misshapen.
  static RegionNet Load(const std::filesystem::path& path);

  // Logits (Classes() planes) of the same height and width as `input`, which
  // has Inputs() planes; any size (padded with zeros to a multiple of
  // Multiple() inside, as in training).
  FeatureMap Forward(const FeatureMap& input) const;

  int Inputs() const { return inputs_; }
  int Classes() const { return head_.cout; }
  int Multiple() const { return 1 << (int(down_.size()) - 1); }
  std::vector<int> Widths() const;
  size_t Parameters() const;
  const std::string& Source() const { return source_; }
  // The cell size of the maps it was trained on (metadata "cell_m"; 0.1 m if absent).
  double CellSize() const { return cell_m_; }

 private:
  struct Conv {
    int cin = 0, cout = 0, kernel = 3;
    std::vector<float> weight;  // cout x (cin * kernel * kernel), PyTorch's order
    std::vector<float> bias;    // cout
  };
  struct Block {
    Conv first, second;
  };
  std::vector<Block> down_, up_;
  Conv head_;
  int inputs_ = 0;
  double cell_m_ = 0.1;
  std::string source_;
};

// While one is alive, sgemm (and so RegionNet::Forward) runs in the calling
// thread: for callers that already run one forward pass per core. OpenBLAS's
// own workers otherwise spin beside them for cores they do not get (the two
// floors of a 10M-point scan: 0.24 s with them, 0.21 s without). The thread
// count is the process's: it is restored when the last one is destroyed.
class SingleThreadedBlas {
 public:
  SingleThreadedBlas();
  ~SingleThreadedBlas();
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;
};

}  // namespace openplace
