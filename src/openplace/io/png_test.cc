#include "openplace/io/png.h"

#include <gtest/gtest.h>

#include "openplace/testing/test_util.h"

namespace openplace {
namespace {

TEST(Png, Gray16LabelImageRoundTripsExactly) {
  const auto dir = testing_util::ScratchDir();
  Image16 labels(37, 11, 1);
  for (int y = 0; y < labels.height; ++y)
    for (int x = 0; x < labels.width; ++x) labels.at(x, y) = static_cast<uint16_t>(x * 1000 + y * 7);
  WritePng(dir / "l.png", labels);
  const Image16 back = ReadPngGray16(dir / "l.png");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 11);
  EXPECT_EQ(back.pixels, labels.pixels);
}

TEST(Png, RgbIsReadAsLuminanceAndGrayRoundTrips) {
  const auto dir = testing_util::ScratchDir();
  Image8 rgb(4, 2, 3);
  for (int x = 0; x < 4; ++x) {
    rgb.at(x, 0, 0) = rgb.at(x, 0, 1) = rgb.at(x, 0, 2) = static_cast<uint8_t>(60 * x);
    rgb.at(x, 1, 0) = 255;  // pure red is darker than white
  }
  WritePng(dir / "c.png", rgb);
  const Image8 gray = ReadPngGray8(dir / "c.png");
  for (int x = 0; x < 4; ++x) EXPECT_NEAR(gray.at(x, 0), 60 * x, 1);
  EXPECT_LT(gray.at(0, 1), 100);
  EXPECT_GT(gray.at(0, 1), 30);
  Image8 g(3, 3, 1, 200);
  g.at(1, 1) = 0;
  WritePng(dir / "g.png", g);
  EXPECT_EQ(ReadPngGray8(dir / "g.png").pixels, g.pixels);
}

TEST(Png, NotAPngAndTooLargeAreErrors) {
  const auto dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "x.png", "GIF89a....");
  testing_util::ExpectFileError([&] { ReadPngGray8(dir / "x.png"); }, "not a PNG");
  WritePng(dir / "big.png", Image8(100, 100, 1));
  testing_util::ExpectFileError([&] { ReadPngGray8(dir / "big.png", 50); }, "larger than the limit");
}

}  // namespace
}  // namespace openplace
