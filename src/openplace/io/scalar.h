#pragma once
// Binary scalar types shared by the PLY and PCD readers, and the column
// decoders they use. Decoding is column-wise with the type switch outside the
// loop: no per-point virtual call, no per-point string.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace openplace::io_internal {

enum class ScalarType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// Calls visit(T{}) with the C++ type T that `t` stands for and returns what
// it returns: the one switch over the scalar types, so that a decoder written
// as a generic lambda is instantiated once per type with the switch outside
// its loop.
template <typename Visit>
decltype(auto) VisitScalarType(ScalarType t, Visit&& visit) {
  switch (t) {
    case ScalarType::kInt8:
      return visit(int8_t{});
    case ScalarType::kUint8:
      return visit(uint8_t{});
    case ScalarType::kInt16:
      return visit(int16_t{});
    case ScalarType::kUint16:
      return visit(uint16_t{});
    case ScalarType::kInt32:
      return visit(int32_t{});
    case ScalarType::kUint32:
      return visit(uint32_t{});
    case ScalarType::kFloat32:
      return visit(float{});
    case ScalarType::kFloat64:
      break;
  }
  return visit(double{});
}

inline size_t ScalarSize(ScalarType t) {
  return VisitScalarType(t, [](auto tag) { return sizeof(tag); });
}

inline bool IsFloat(ScalarType t) { return t == ScalarType::kFloat32 || t == ScalarType::kFloat64; }

std::string ScalarName(ScalarType t);

// PLY spellings: char uchar short ushort int uint float double and
// int8 uint8 int16 uint16 int32 uint32 float32 float64.
std::optional<ScalarType> ParsePlyScalar(std::string_view name);

template <typename T>
inline T LoadScalar(const char* p, bool swap) {
  T value;
  if constexpr (sizeof(T) == 1) {
    std::memcpy(&value, p, 1);
  } else {
    using U = std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U bits;
    std::memcpy(&bits, p, sizeof(U));
    if (swap) {
      if constexpr (sizeof(T) == 2) bits = __builtin_bswap16(bits);
      if constexpr (sizeof(T) == 4) bits = __builtin_bswap32(bits);
      if constexpr (sizeof(T) == 8) bits = __builtin_bswap64(bits);
    }
    std::memcpy(&value, &bits, sizeof(T));
  }
  return value;
}

inline double LoadAsDouble(const char* p, ScalarType t, bool swap) {
  return VisitScalarType(t, [&](auto tag) { return static_cast<double>(LoadScalar<decltype(tag)>(p, swap)); });
}

// Re-centring of coordinates far from the origin (survey scans at 10^6 m):
// each axis's offset is its first finite value rounded to a whole unit when
// that lies beyond `beyond`, else 0, and is subtracted in double before the
// value becomes float, so that a double coordinate keeps its precision.
struct AxisRecenter {
  double beyond = 1e4;
  double offset[3] = {0, 0, 0};
  bool decided[3] = {false, false, false};
  void Decide(int axis, double first) {
    if (decided[axis] || !std::isfinite(first)) return;
    decided[axis] = true;
    if (std::abs(first) > beyond) offset[axis] = std::round(first);
  }
  float Apply(int axis, double v) {
    Decide(axis, v);
    return static_cast<float>(v - offset[axis]);
  }
  bool Any() const { return offset[0] != 0 || offset[1] != 0 || offset[2] != 0; }
};
// The step between neighbouring float32 values at the offset's size: what
// precision a float32 file far from the origin has kept (0 when re-centring
// was not needed).
inline double Float32StepAt(const AxisRecenter& r) {
  double m = 0;
  for (double o : r.offset) m = std::max(m, std::abs(o));
  return m > 0 ? std::ldexp(1.0, std::ilogb(m) - 23) : 0.0;
}
struct ShiftToFloat {
  double offset = 0;
  template <typename T>
  float operator()(T v) const {
    return static_cast<float>(static_cast<double>(v) - offset);
  }
};

// Converters from a decoded source value to the stored attribute.
struct ToFloat {
  template <typename T>
  float operator()(T v) const {
    return static_cast<float>(v);
  }
};
// Colour channel: integers are 0..255 (wider ints clamp), floats are 0..1.
struct ToColor {
  template <typename T>
  uint8_t operator()(T v) const {
    if constexpr (std::is_floating_point_v<T>) {
      if (!(v > 0)) return 0;  // NaN too
      if (v >= 1) return 255;
      return static_cast<uint8_t>(std::lround(v * 255.0));
    } else {
      if (v <= 0) return 0;
      if (v >= 255) return 255;
      return static_cast<uint8_t>(v);
    }
  }
};
struct ToInt32 {
  template <typename T>
  int32_t operator()(T v) const {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v) || v > 2147483647.0 || v < -2147483648.0) return -1;
      return static_cast<int32_t>(std::lround(v));
    } else if constexpr (std::is_same_v<T, uint32_t>) {
      return v > 2147483647u ? -1 : static_cast<int32_t>(v);
    } else {
      return static_cast<int32_t>(v);
    }
  }
};

// Decodes `count` records of `stride` bytes starting at `base`, reading the
// field at `offset` of type `type`, converting with `convert` and writing to
// out[i * out_stride] (out_stride in units of Out).
template <typename Out, typename Convert>
void DecodeColumn(const char* base, size_t count, size_t stride, size_t offset, ScalarType type, bool swap, Out* out,
                  size_t out_stride, Convert convert) {
  auto run = [&](auto tag) {
    using T = decltype(tag);
    const char* p = base + offset;
    for (size_t i = 0; i < count; ++i, p += stride) out[i * out_stride] = convert(LoadScalar<T>(p, swap));
  };
  VisitScalarType(type, run);
}

// Splits a header line at spaces and tabs.
std::vector<std::string_view> SplitWords(std::string_view line);

// Parses a decimal number token (integers and floats, "nan"/"inf" allowed).
std::optional<double> ParseNumber(std::string_view token);

// Which role a vertex property plays.
enum class Field { kNone, kX, kY, kZ, kRed, kGreen, kBlue, kLabel, kInstance };
Field ClassifyField(std::string_view name);

}  // namespace openplace::io_internal
