#include "openplace/io/safetensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "openplace/testing/test_util.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

TensorData Floats(const std::string& name, std::vector<int64_t> shape, const std::vector<float>& values) {
  TensorData t{name, TensorDType::kF32, std::move(shape), std::vector<uint8_t>(values.size() * 4)};
  std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
  return t;
}

TensorData Halves(const std::string& name, std::vector<int64_t> shape, const std::vector<float>& values) {
  TensorData t{name, TensorDType::kF16, std::move(shape), std::vector<uint8_t>(values.size() * 2)};
  for (size_t i = 0; i < values.size(); ++i) {
    const uint16_t h = FloatToHalf(values[i]);
    std::memcpy(t.bytes.data() + 2 * i, &h, 2);
  }
  return t;
}

TEST(Half, ArrayConversionsMatchTheScalarOnesOnEveryValue) {
  std::vector<uint16_t> all(65536);
  for (size_t h = 0; h < all.size(); ++h) all[h] = uint16_t(h);
  std::vector<float> half(all.size()), bf16(all.size());
  HalfToFloatArray(all.data(), all.size(), half.data());
  BFloat16ToFloatArray(all.data(), all.size(), bf16.data());
  for (size_t h = 0; h < all.size(); ++h) {
    const float a = HalfToFloat(uint16_t(h)), b = BFloat16ToFloat(uint16_t(h));
    uint32_t got, want;
    std::memcpy(&got, &half[h], 4);
    std::memcpy(&want, &a, 4);
    ASSERT_EQ(got, want) << "half " << h;  // bit for bit, nan payloads and signed zeros included
    std::memcpy(&got, &bf16[h], 4);
    std::memcpy(&want, &b, 4);
    ASSERT_EQ(got, want) << "bfloat16 " << h;
  }
}

TEST(Half, ConvertsExactlyRepresentableValuesBothWays) {
  for (const float v : {0.0f, -0.0f, 1.0f, -2.5f, 65504.0f, 6.103515625e-05f /* min normal */,
                        5.960464477539063e-08f /* min subnormal */, 0.333251953125f}) {
    EXPECT_EQ(HalfToFloat(FloatToHalf(v)), v) << v;
  }
  EXPECT_TRUE(std::isinf(HalfToFloat(FloatToHalf(1e6f))));
  EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(std::nanf("")))));
  EXPECT_EQ(FloatToHalf(1.0f + 1.0f / 4096), FloatToHalf(1.0f));  // ties to even
  EXPECT_EQ(BFloat16ToFloat(0x3F80), 1.0f);
  // Every half value survives half -> float -> half.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7C00) == 0x7C00 && (h & 0x3FF)) continue;  // nan payloads
    ASSERT_EQ(FloatToHalf(HalfToFloat(uint16_t(h))), h) << h;
  }
}

TEST(SafeTensors, RoundTripsAndChecksShapes) {
  const fs::path dir = testing_util::ScratchDir();
  WriteSafeTensors(dir / "model.safetensors",
                   {Floats("a.weight", {2, 3}, {1, 2, 3, 4, 5, 6}), Halves("b", {3}, {0.5f, -1.0f, 2.0f})},
                   {{"format", "pt"}});
  const SafeTensors st = SafeTensors::Open(dir);  // the directory form finds model.safetensors
  EXPECT_EQ(st.size(), 2u);
  EXPECT_EQ(st.Metadata()["format"], "pt");
  const TensorView& a = st.Get("a.weight", {2, 3});
  EXPECT_EQ(a.ToFloat(), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(st.Get("b").ToFloat(), (std::vector<float>{0.5f, -1.0f, 2.0f}));
  testing_util::ExpectFileError([&] { st.Get("a.weight", {3, 2}); }, "a.weight has shape [2, 3], expected [3, 2]");
  testing_util::ExpectFileError([&] { st.Get("c"); }, "missing tensor c");
}

TEST(SafeTensors, ShardedModelsAndBadFiles) {
  const fs::path dir = testing_util::ScratchDir();
  WriteSafeTensors(dir / "model-00001-of-00002.safetensors", {Floats("x", {1}, {7})});
  WriteSafeTensors(dir / "model-00002-of-00002.safetensors", {Floats("y", {2}, {8, 9})});
  testing_util::WriteBytes(dir / "model.safetensors.index.json",
                           R"({"metadata": {}, "weight_map": {"x": "model-00001-of-00002.safetensors",
                               "y": "model-00002-of-00002.safetensors"}})");
  const SafeTensors st = SafeTensors::Open(dir);
  EXPECT_EQ(st.Get("y").ToFloat(), (std::vector<float>{8, 9}));
  fs::remove(dir / "model-00002-of-00002.safetensors");
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir); }, "shard listed in the index is missing");

  // A header that lies about its length, a range past the end, a size that does not match.
  const auto write_raw = [&](const std::string& file, uint64_t header_size, const std::string& rest) {
    std::string bytes;
    testing_util::AppendRaw<uint64_t>(bytes, header_size);
    testing_util::WriteBytes(dir / file, bytes + rest);
  };
  write_raw("long.safetensors", 1000, "{}");
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir / "long.safetensors"); }, "runs past the end");
  const std::string header = R"({"t": {"dtype": "F32", "shape": [4], "data_offsets": [0, 16]}})";
  write_raw("short.safetensors", header.size(), header + std::string(8, '\0'));
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir / "short.safetensors"); }, "byte range outside the file");
  const std::string wrong = R"({"t": {"dtype": "F32", "shape": [3], "data_offsets": [0, 8]}})";
  write_raw("wrong.safetensors", wrong.size(), wrong + std::string(8, '\0'));
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir / "wrong.safetensors"); }, "8 bytes for shape [3]");
  // A shape whose element count overflows 64 bits (it wrapped to a "matching" size before).
  const std::string huge = R"({"t": {"dtype": "F32", "shape": [4294967296, 4294967296], "data_offsets": [0, 0]}})";
  write_raw("huge.safetensors", huge.size(), huge);
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir / "huge.safetensors"); }, "does not fit");
  testing_util::WriteBytes(dir / "json.safetensors", std::string("\x04\0\0\0\0\0\0\0{{{{", 12));
  testing_util::ExpectFileError([&] { SafeTensors::Open(dir / "json.safetensors"); }, "not valid JSON");
}

}  // namespace
}  // namespace openplace
