#include "openplace/segment/region_net.h"

#include <cblas.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "openplace/io/safetensors.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

namespace fs = std::filesystem;
// tools/train_region_net.py --fixture: a random 3-level network (widths
// 4, 6, 8) with non-trivial batch norm statistics, folded, and PyTorch's
// logits on a 22 x 37 input (not a multiple of 4, so the padding is checked).
const fs::path kFixture = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "region_net" / "fixture.safetensors";

FeatureMap FromTensor(const TensorView& t) {
  FeatureMap m(int(t.shape[0]), int(t.shape[1]), int(t.shape[2]));
  t.ToFloat(m.data.data());
  return m;
}

TEST(RegionNet, ForwardMatchesPyTorchOnTheFixture) {
  const RegionNet net = RegionNet::Load(kFixture);
  EXPECT_EQ(net.Widths(), (std::vector<int>{4, 6, 8}));
  EXPECT_EQ(net.Inputs(), 4);
  EXPECT_EQ(net.Classes(), 4);
  EXPECT_EQ(net.Multiple(), 4);
  const SafeTensors st = SafeTensors::Open(kFixture);
  const FeatureMap input = FromTensor(st.Get("fixture.input"));
  const FeatureMap want = FromTensor(st.Get("fixture.logits"));
  const FeatureMap got = net.Forward(input);
  ASSERT_EQ(got.channels, want.channels);
  ASSERT_EQ(got.height, 22);
  ASSERT_EQ(got.width, 37);
  double worst = 0, scale = 0;
  for (size_t i = 0; i < want.data.size(); ++i) {
    worst = std::max(worst, double(std::abs(got.data[i] - want.data[i])));
    scale = std::max(scale, double(std::abs(want.data[i])));
  }
  EXPECT_GT(scale, 0.05);  // the logits are not all zero: the test can fail
  EXPECT_LT(worst, 1e-4) << "largest |C++ - PyTorch| over " << want.data.size() << " logits";
}

TEST(RegionNet, ALargeFloorGoesThroughInBandsWithTheSameLogitsAsOneBand) {
  // A floor wide enough that the 3 x 3 convolutions split their column buffer
  // into several bands of rows: the logits must not depend on the banding,
  // so each output cell equals the one computed on a crop holding its
  // receptive field.
  const RegionNet net = RegionNet::Load(kFixture);
  FeatureMap big(4, 40, 2100);
  for (size_t i = 0; i < big.data.size(); ++i) big.data[i] = float((i * 2654435761u) % 1000) / 1000.0f;
  const FeatureMap all = net.Forward(big);
  FeatureMap crop(4, 40, 64);
  for (int c = 0; c < 4; ++c)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 64; ++x) crop.at(c, x, y) = big.at(c, x, y);
  const FeatureMap part = net.Forward(crop);
  // Cells far from the crop's cut (receptive field: 2 * (2 + 2 * 2 + 4 * 2) cells) agree.
  for (int c = 0; c < 4; ++c)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 20; ++x) ASSERT_NEAR(all.at(c, x, y), part.at(c, x, y), 1e-4) << c << " " << x << " " << y;
}

TEST(RegionNet, MissingTensorsAndWrongInputsAreClearErrors) {
  const fs::path dir = fs::temp_directory_path() / "openplace_region_net_test";
  fs::create_directories(dir);
  WriteSafeTensors(dir / "empty.safetensors", {});
  try {
    RegionNet::Load(dir / "empty.safetensors");
    FAIL() << "loaded a file with no network";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("down.0.conv0.weight"), std::string::npos) << e.what();
  }
  const RegionNet net = RegionNet::Load(kFixture);
  EXPECT_THROW(net.Forward(FeatureMap(3, 8, 8)), Error);
  fs::remove_all(dir);
}

TEST(RegionNet, SingleThreadedBlasGivesTheSameLogitsAndRestoresTheThreadCount) {
  const RegionNet net = RegionNet::Load(kFixture);
  FeatureMap input(net.Inputs(), 40, 56);
  for (size_t i = 0; i < input.data.size(); ++i) input.data[i] = static_cast<float>((i * 7919) % 101) / 100.0f;
  const FeatureMap threaded = net.Forward(input);
  const int before = openblas_get_num_threads();
  {
    const SingleThreadedBlas outer;
    EXPECT_EQ(openblas_get_num_threads(), 1);
    {
      const SingleThreadedBlas inner;
      EXPECT_EQ(openblas_get_num_threads(), 1);
    }
    EXPECT_EQ(openblas_get_num_threads(), 1);  // the outer one still holds
    const FeatureMap single = net.Forward(input);
    ASSERT_EQ(single.data.size(), threaded.data.size());
    for (size_t i = 0; i < single.data.size(); ++i) ASSERT_NEAR(single.data[i], threaded.data[i], 1e-4) << i;
  }
  EXPECT_EQ(openblas_get_num_threads(), before);
}

}  // namespace
}  // namespace openplace
