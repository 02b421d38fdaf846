#pragma once
// Reading (and, for tests and tools, writing) Hugging Face safetensors files:
// an 8-byte little-endian header length, a JSON header naming every tensor's
// dtype, shape and byte range, then the raw data. Files are memory-mapped and
// tensors are views into the map, so loading a model never copies its weights
// twice. A model directory may hold one `model.safetensors` or shards listed
// in `model.safetensors.index.json`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "openplace/util/mapped_file.h"

namespace openplace {

enum class TensorDType { kF32, kF16, kBF16 };
std::string TensorDTypeName(TensorDType dtype);  // "F32", "F16", "BF16"
size_t TensorDTypeSize(TensorDType dtype);

struct TensorView {
  std::string name;
  TensorDType dtype = TensorDType::kF32;
  std::vector<int64_t> shape;
  const uint8_t* data = nullptr;  // into the mapped file
  size_t bytes = 0;
  std::string file;  // which file it lives in
  int64_t numel() const;
  // The values as float32 (float16 and bfloat16 converted exactly).
  void ToFloat(float* out) const;
  std::vector<float> ToFloat() const;
};

class SafeTensors {
 public:
  // A .safetensors file, or a directory with model.safetensors or a sharded
  // model.safetensors.index.json. Throws FileError naming the file and the
  // problem (truncated header, bad JSON, a range outside the file, a size that
  // does not match dtype and shape, a shard that is missing).
  static SafeTensors Open(const std::filesystem::path& path);

  const TensorView* Find(const std::string& name) const;
  // The tensor, checked against `shape` (empty: any); throws FileError naming
  // the tensor and what was expected.
  const TensorView& Get(const std::string& name, const std::vector<int64_t>& shape = {}) const;
  std::vector<std::string> Names() const;
  const nlohmann::json& Metadata() const { return metadata_; }
  size_t size() const { return tensors_.size(); }

 private:
  void AddFile(const std::filesystem::path& path);
  std::vector<std::shared_ptr<MappedFile>> files_;
  std::map<std::string, TensorView> tensors_;
  nlohmann::json metadata_ = nlohmann::json::object();
};

struct TensorData {
  std::string name;
  TensorDType dtype = TensorDType::kF32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  // little-endian values
};
// Writes a .safetensors file atomically (tensors in the given order).
void WriteSafeTensors(const std::filesystem::path& path, const std::vector<TensorData>& tensors,
                      const nlohmann::json& metadata = nlohmann::json::object());

// IEEE 754 half and bfloat16 to float (all values, subnormals and infinities included).
float HalfToFloat(uint16_t h);
float BFloat16ToFloat(uint16_t b);
uint16_t FloatToHalf(float f);  // round to nearest even
// The same conversions over arrays, branch-free so that they vectorise (the
// CLIP products widen float16 / bfloat16 weights block by block this way).
void HalfToFloatArray(const uint16_t* in, size_t count, float* out);
void BFloat16ToFloatArray(const uint16_t* in, size_t count, float* out);

}  // namespace openplace
