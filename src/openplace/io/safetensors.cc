#include "openplace/io/safetensors.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>

#include "openplace/io/json_number.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/enum_names.h"
#include "openplace/util/error.h"

namespace openplace {

using json = nlohmann::json;

namespace {
constexpr EnumName<TensorDType> kTensorDTypeNames[] = {
    {TensorDType::kF32, "F32"}, {TensorDType::kF16, "F16"}, {TensorDType::kBF16, "BF16"}};
}  // namespace

std::string TensorDTypeName(TensorDType dtype) {
  return std::string(NameOfEnum<TensorDType>(kTensorDTypeNames, dtype));
}

size_t TensorDTypeSize(TensorDType dtype) { return dtype == TensorDType::kF32 ? 4 : 2; }

float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000) << 16;
  const uint32_t exponent = (h >> 10) & 0x1F;
  uint32_t mantissa = h & 0x3FF;
  uint32_t bits;
  if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400) == 0);
      bits = sign | uint32_t(127 - 15 - e) << 23 | (mantissa & 0x3FF) << 13;
    }
  } else if (exponent == 31) {
    bits = sign | 0x7F800000u | mantissa << 13;  // inf or nan
  } else {
    bits = sign | (exponent + 127 - 15) << 23 | mantissa << 13;
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

float BFloat16ToFloat(uint16_t b) {
  const uint32_t bits = uint32_t(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t FloatToHalf(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const uint32_t sign = (bits >> 16) & 0x8000;
  const int32_t exponent = int32_t((bits >> 23) & 0xFF) - 127 + 15;
  uint32_t mantissa = bits & 0x7FFFFF;
  if (((bits >> 23) & 0xFF) == 0xFF) return uint16_t(sign | 0x7C00 | (mantissa ? 0x200 : 0));  // inf, nan
  if (exponent >= 31) return uint16_t(sign | 0x7C00);                                          // overflow
  if (exponent <= 0) {                                                                         // subnormal or zero
    if (exponent < -10) return uint16_t(sign);
    mantissa |= 0x800000;
    const int shift = 14 - exponent;
    uint32_t half = mantissa >> shift;
    const uint32_t rest = mantissa & ((1u << shift) - 1), halfway = 1u << (shift - 1);
    if (rest > halfway || (rest == halfway && (half & 1))) ++half;
    return uint16_t(sign | half);
  }
  uint32_t half = sign | uint32_t(exponent) << 10 | mantissa >> 13;
  const uint32_t rest = mantissa & 0x1FFF;
  if (rest > 0x1000 || (rest == 0x1000 && (half & 1))) ++half;  // may carry into the exponent: correct
  return uint16_t(half);
}

int64_t TensorView::numel() const {
  return std::accumulate(shape.begin(), shape.end(), int64_t(1), std::multiplies<int64_t>());
}

// Not under ThreadSanitizer: the ifunc resolver runs while the program is being
// loaded, before TSan's runtime is set up, and crashes it; the baseline copy is used.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define OPENPLACE_MULTIVERSION __attribute__((target_clones("avx2,fma", "default")))
#else
#define OPENPLACE_MULTIVERSION
#endif

OPENPLACE_MULTIVERSION void HalfToFloatArray(const uint16_t* in, size_t count, float* out) {
  for (size_t i = 0; i < count; ++i) {
    const uint32_t h = in[i];
    const uint32_t magnitude = h & 0x7FFFu;
    // Exponent and mantissa moved into float position, then scaled by 2^(127 - 15):
    // exact for normal and subnormal halves (the product renormalises subnormals).
    uint32_t bits = std::bit_cast<uint32_t>(std::bit_cast<float>(magnitude << 13) * 0x1p112f);
    bits = magnitude >= 0x7C00u ? (0x7F800000u | (magnitude & 0x3FFu) << 13) : bits;  // inf and nan
    out[i] = std::bit_cast<float>(bits | (h & 0x8000u) << 16);
  }
}

OPENPLACE_MULTIVERSION void BFloat16ToFloatArray(const uint16_t* in, size_t count, float* out) {
  for (size_t i = 0; i < count; ++i) out[i] = std::bit_cast<float>(uint32_t(in[i]) << 16);
}

void TensorView::ToFloat(float* out) const {
  const size_t n = size_t(numel());
  if (n == 0) return;  // `out` may be the null data() of an empty vector
  switch (dtype) {
    case TensorDType::kF32:
      std::memcpy(out, data, n * 4);
      break;
    case TensorDType::kF16:
      if (reinterpret_cast<uintptr_t>(data) % 2 == 0) {
        HalfToFloatArray(reinterpret_cast<const uint16_t*>(data), n, out);
        break;
      }
      for (size_t i = 0; i < n; ++i) {
        uint16_t h;
        std::memcpy(&h, data + 2 * i, 2);
        out[i] = HalfToFloat(h);
      }
      break;
    case TensorDType::kBF16:
      for (size_t i = 0; i < n; ++i) {
        uint16_t b;
        std::memcpy(&b, data + 2 * i, 2);
        out[i] = BFloat16ToFloat(b);
      }
      break;
  }
}

std::vector<float> TensorView::ToFloat() const {
  std::vector<float> out(static_cast<size_t>(numel()));
  ToFloat(out.data());
  return out;
}

namespace {

bool ParseDType(const std::string& name, TensorDType& dtype) {
  const auto found = FindEnumName<TensorDType>(kTensorDTypeNames, name);
  if (found) dtype = *found;
  return found.has_value();
}

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace

void SafeTensors::AddFile(const std::filesystem::path& path) {
  auto file = std::make_shared<MappedFile>(path);
  const std::string where = path.string();
  if (file->size() < 8) throw FileError(where, "too short for a safetensors header");
  uint64_t header_size = 0;
  for (int i = 7; i >= 0; --i) header_size = (header_size << 8) | uint8_t(file->data()[i]);
  if (header_size > file->size() - 8 || header_size > (uint64_t(100) << 20)) {
    throw FileError(where, "header length " + std::to_string(header_size) + " runs past the end of the file");
  }
  json header;
  try {
    header = json::parse(std::string_view(file->data() + 8, size_t(header_size)));
  } catch (const json::exception& e) {
    throw FileError(where, std::string("header is not valid JSON: ") + e.what());
  }
  if (!header.is_object()) throw FileError(where, "header is not a JSON object");
  const uint8_t* base = reinterpret_cast<const uint8_t*>(file->data()) + 8 + header_size;
  const uint64_t data_size = file->size() - 8 - header_size;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      for (const auto& [k, v] : entry.items()) metadata_[k] = v;
      continue;
    }
    TensorView view;
    view.name = name;
    view.file = where;
    try {
      if (!ParseDType(entry.at("dtype").get<std::string>(), view.dtype)) {
        throw FileError(where, "tensor " + name + ": unsupported dtype " + entry.at("dtype").get<std::string>() +
                                   " (F32, F16 and BF16 are read)");
      }
      view.shape = JsonIntegersAt<int64_t>(entry, "shape");
      const auto offsets = JsonIntegersAt<uint64_t>(entry, "data_offsets");
      if (offsets.size() != 2 || offsets[0] > offsets[1] || offsets[1] > data_size) {
        throw FileError(where, "tensor " + name + ": byte range outside the file");
      }
      // The element count is built up against the bytes the tensor has, so a
      // lying shape cannot overflow it.
      uint64_t elements = 1;
      const uint64_t limit = uint64_t(offsets[1] - offsets[0]);
      for (const int64_t d : view.shape) {
        if (d < 0) throw FileError(where, "tensor " + name + ": negative dimension");
        if (d == 0) {
          elements = 0;
          break;
        }
        if (elements > limit / uint64_t(d)) {
          throw FileError(where, "tensor " + name + ": shape " + ShapeString(view.shape) + " does not fit its " +
                                     std::to_string(limit) + " bytes");
        }
        elements *= uint64_t(d);
      }
      view.data = base + offsets[0];
      view.bytes = size_t(offsets[1] - offsets[0]);
      if (uint64_t(view.numel()) * TensorDTypeSize(view.dtype) != view.bytes) {
        throw FileError(where, "tensor " + name + ": " + std::to_string(view.bytes) + " bytes for shape " +
                                   ShapeString(view.shape) + " of " + TensorDTypeName(view.dtype));
      }
    } catch (const json::exception& e) {
      throw FileError(where, "tensor " + name + ": " + e.what());
    }
    if (!tensors_.emplace(name, view).second) throw FileError(where, "tensor " + name + " appears twice");
  }
  files_.push_back(std::move(file));
}

SafeTensors SafeTensors::Open(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  SafeTensors st;
  if (!fs::is_directory(path)) {
    if (!fs::exists(path)) throw FileError(path.string(), "no such file");
    st.AddFile(path);
    return st;
  }
  const fs::path index = path / "model.safetensors.index.json";
  if (fs::exists(index)) {
    json doc;
    try {
      doc = json::parse(ReadFileToString(index, size_t(1) << 26));
    } catch (const json::exception& e) {
      throw FileError(index.string(), std::string("not valid JSON: ") + e.what());
    }
    if (!doc.contains("weight_map") || !doc["weight_map"].is_object()) throw FileError(index.string(), "no weight_map");
    std::vector<std::string> shards;
    for (const auto& [tensor, file] : doc["weight_map"].items()) {
      if (!file.is_string())
        throw FileError(index.string(), "weight_map: the shard of " + tensor + " is not a file name");
      const std::string f = file.get<std::string>();
      if (f.empty() || f.find('/') != std::string::npos || f == "." || f == "..") {
        throw FileError(index.string(), "weight_map: shard '" + f + "' is not a file name in the model directory");
      }
      if (std::find(shards.begin(), shards.end(), f) == shards.end()) shards.push_back(f);
    }
    std::sort(shards.begin(), shards.end());
    for (const auto& shard : shards) {
      if (!fs::exists(path / shard)) throw FileError((path / shard).string(), "shard listed in the index is missing");
      st.AddFile(path / shard);
    }
    for (const auto& [tensor, file] : doc["weight_map"].items()) {
      if (!st.Find(tensor)) throw FileError(index.string(), "tensor " + tensor + " is in no shard");
    }
    return st;
  }
  if (fs::exists(path / "model.safetensors")) {
    st.AddFile(path / "model.safetensors");
    return st;
  }
  throw FileError(path.string(), "no model.safetensors or model.safetensors.index.json in this directory");
}

const TensorView* SafeTensors::Find(const std::string& name) const {
  const auto it = tensors_.find(name);
  return it == tensors_.end() ? nullptr : &it->second;
}

const TensorView& SafeTensors::Get(const std::string& name, const std::vector<int64_t>& shape) const {
  const TensorView* t = Find(name);
  const std::string where = files_.empty() ? std::string("safetensors") : files_.front()->path().string();
  if (t == nullptr) throw FileError(where, "missing tensor " + name);
  if (!shape.empty() && t->shape != shape) {
    throw FileError(t->file,
                    "tensor " + name + " has shape " + ShapeString(t->shape) + ", expected " + ShapeString(shape));
  }
  return *t;
}

std::vector<std::string> SafeTensors::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, view] : tensors_) names.push_back(name);
  return names;
}

void WriteSafeTensors(const std::filesystem::path& path, const std::vector<TensorData>& tensors,
                      const nlohmann::json& metadata) {
  json header = json::object();
  uint64_t offset = 0;
  for (const TensorData& t : tensors) {
    const int64_t n = std::accumulate(t.shape.begin(), t.shape.end(), int64_t(1), std::multiplies<int64_t>());
    Require(uint64_t(n) * TensorDTypeSize(t.dtype) == t.bytes.size(),
            "safetensors: " + t.name + " has the wrong byte count");
    header[t.name] = {
        {"dtype", TensorDTypeName(t.dtype)}, {"shape", t.shape}, {"data_offsets", {offset, offset + t.bytes.size()}}};
    offset += t.bytes.size();
  }
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::string text = header.dump();
  while ((text.size() + 8) % 8 != 0) text += ' ';  // align the data to 8 bytes, as the reference writer does
  std::string bytes(8, '\0');
  uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) bytes[size_t(i)] = char((n >> (8 * i)) & 0xFF);
  bytes += text;
  for (const TensorData& t : tensors) bytes.append(reinterpret_cast<const char*>(t.bytes.data()), t.bytes.size());
  AtomicFile file(path);
  file.Write(bytes.data(), bytes.size());
  file.Commit();
}

}  // namespace openplace
