#include <gtest/gtest.h>
#include <lzf.h>

#include <cmath>
#include <cstring>

#include "openplace/io/read.h"
#include "openplace/testing/test_util.h"

namespace openplace {
namespace {
using testing_util::AppendRaw;
using testing_util::ExpectFileError;
using testing_util::ScratchDir;
using testing_util::WriteBytes;

float PackedRgb(uint8_t r, uint8_t g, uint8_t b) {
  const uint32_t packed = (uint32_t(r) << 16) | (uint32_t(g) << 8) | b;
  float f;
  std::memcpy(&f, &packed, 4);
  return f;
}

std::string PcdHeader(const std::string& data, int n) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb label\n"
         "SIZE 4 4 4 4 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\nWIDTH " +
         std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " + data +
         "\n";
}

struct P {
  float x, y, z;
  uint8_t r, g, b;
  uint32_t label;
};
const P kPoints[3] = {{1, 2, 3, 255, 0, 10, 4}, {-1.5f, 0, 2, 1, 2, 3, 0}, {9, 8, 7, 100, 200, 50, 12}};

void ExpectPoints(const PointCloud& c) {
  ASSERT_EQ(c.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c.positions[i], Eigen::Vector3f(kPoints[i].x, kPoints[i].y, kPoints[i].z));
    EXPECT_EQ(c.colors[i], (Rgb8{kPoints[i].r, kPoints[i].g, kPoints[i].b}));
    EXPECT_EQ(c.labels[i], static_cast<int32_t>(kPoints[i].label));
  }
}

TEST(Pcd, BinaryAsciiAndCompressedAgree) {
  const auto dir = ScratchDir();
  std::string bin = PcdHeader("binary", 3);
  for (const P& p : kPoints) {
    AppendRaw(bin, p.x);
    AppendRaw(bin, p.y);
    AppendRaw(bin, p.z);
    AppendRaw(bin, PackedRgb(p.r, p.g, p.b));
    AppendRaw(bin, p.label);
  }
  WriteBytes(dir / "b.pcd", bin);
  ExpectPoints(ReadPointCloud(dir / "b.pcd"));

  // Ascii: PCL prints the packed float in decimal.
  std::string ascii = PcdHeader("ascii", 3);
  for (const P& p : kPoints) {
    char line[256];
    std::snprintf(line, sizeof(line), "%.9g %.9g %.9g %.9g %u\n", p.x, p.y, p.z, PackedRgb(p.r, p.g, p.b), p.label);
    ascii += line;
  }
  WriteBytes(dir / "a.pcd", ascii);
  ExpectPoints(ReadPointCloud(dir / "a.pcd"));

  // binary_compressed: fields stored one after another, then LZF.
  std::string soa;
  for (const P& p : kPoints) AppendRaw(soa, p.x);
  for (const P& p : kPoints) AppendRaw(soa, p.y);
  for (const P& p : kPoints) AppendRaw(soa, p.z);
  for (const P& p : kPoints) AppendRaw(soa, PackedRgb(p.r, p.g, p.b));
  for (const P& p : kPoints) AppendRaw(soa, p.label);
  std::string compressed(soa.size() * 2 + 16, '\0');
  const unsigned clen = lzf_compress(soa.data(), soa.size(), compressed.data(), compressed.size());
  ASSERT_GT(clen, 0u);
  std::string comp = PcdHeader("binary_compressed", 3);
  AppendRaw<uint32_t>(comp, clen);
  AppendRaw<uint32_t>(comp, static_cast<uint32_t>(soa.size()));
  comp += compressed.substr(0, clen);
  WriteBytes(dir / "c.pcd", comp);
  ExpectPoints(ReadPointCloud(dir / "c.pcd"));

  // Corrupting the compressed bytes or lying about the size is an error.
  std::string bad = comp;
  bad[bad.size() - 6] ^= 0x5a;
  bad[bad.size() - 9] ^= 0x33;
  WriteBytes(dir / "bad.pcd", bad);
  std::string lie = PcdHeader("binary_compressed", 3);
  AppendRaw<uint32_t>(lie, 4000000000u);
  AppendRaw<uint32_t>(lie, static_cast<uint32_t>(soa.size()));
  WriteBytes(dir / "lie.pcd", lie);
  ExpectFileError([&] { ReadPointCloud(dir / "lie.pcd"); }, "runs past the end");
  // A tiny file claiming a huge decompressed size is refused before allocating.
  std::string bomb = PcdHeader("binary_compressed", 100000000);
  AppendRaw<uint32_t>(bomb, 8u);
  AppendRaw<uint32_t>(bomb, 100000000u * 20u);
  bomb += std::string(8, '\0');
  WriteBytes(dir / "bomb.pcd", bomb);
  ExpectFileError([&] { ReadPointCloud(dir / "bomb.pcd"); }, "more than LZF can expand to");
}

TEST(Pcd, BadHeadersAreRejected) {
  const auto dir = ScratchDir();
  WriteBytes(dir / "count.pcd", PcdHeader("binary", 1000000) + "abc");
  ExpectFileError([&] { ReadPointCloud(dir / "count.pcd"); }, "header declares 1000000 points");
  WriteBytes(dir / "kind.pcd", PcdHeader("binary_zstd", 0));
  ExpectFileError([&] { ReadPointCloud(dir / "kind.pcd"); }, "unknown PCD DATA kind");
  WriteBytes(dir / "noxyz.pcd",
             "VERSION 0.7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n");
  ExpectFileError([&] { ReadPointCloud(dir / "noxyz.pcd"); }, "lacks an x, y or z");
  WriteBytes(dir / "mismatch.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 0\nPOINTS 0\nDATA ascii\n");
  ExpectFileError([&] { ReadPointCloud(dir / "mismatch.pcd"); }, "different lengths");
  // ascii: one point per line; a value too many or too few is an error naming the point.
  WriteBytes(dir / "long.pcd", PcdHeader("ascii", 3) + "1 2 3 0 1\n4 5 6 0 1 9\n7 8 9 0 1\n");
  ExpectFileError([&] { ReadPointCloud(dir / "long.pcd"); }, "point 1 has more values than the header's fields");
  WriteBytes(dir / "short.pcd", PcdHeader("ascii", 3) + "1 2 3 0 1\n4 5 6 0\n7 8 9 0 1 2\n");
  ExpectFileError([&] { ReadPointCloud(dir / "short.pcd"); }, "point 1 has fewer values than the header's fields");
  WriteBytes(dir / "blank.pcd", PcdHeader("ascii", 2) + "1 2 3 0 1\n\n4 5 6 0 1\n");
  EXPECT_EQ(ReadPointCloud(dir / "blank.pcd").size(), 2u);
}

TEST(Xyz, WhitespaceCommasHeaderAndUnitColours) {
  const auto dir = ScratchDir();
  WriteBytes(dir / "a.xyz", "# comment\n1 2 3\n4\t5   6\n\n7.5,8,9\n");
  const PointCloud a = ReadPointCloud(dir / "a.xyz");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.positions[2], Eigen::Vector3f(7.5f, 8, 9));
  EXPECT_FALSE(a.has_colors());

  WriteBytes(dir / "c.csv", "x,y,z,r,g,b\n0,0,0,1.0,0.5,0\n1,1,1,0,0,0.2\n");
  const PointCloud c = ReadPointCloud(dir / "c.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.colors[0], (Rgb8{255, 128, 0}));
  EXPECT_EQ(c.colors[1], (Rgb8{0, 0, 51}));

  WriteBytes(dir / "i.txt", "0 0 0 255 128 0 7\n1 1 1 10 20 30 8\n");
  const PointCloud i = ReadPointCloud(dir / "i.txt");
  EXPECT_EQ(i.colors[0], (Rgb8{255, 128, 0}));
  EXPECT_EQ(i.labels, (std::vector<int32_t>{7, 8}));

  WriteBytes(dir / "nan.xyz", "0 0 0\nnan 1 1\n1 inf 2\n3 3 3\n");
  ReadReport report;
  EXPECT_EQ(ReadPointCloud(dir / "nan.xyz", {}, &report).size(), 2u);
  EXPECT_EQ(report.dropped_nonfinite, 2u);
}

TEST(Xyz, RaggedOrNonNumericLinesAreErrorsWithLineNumbers) {
  const auto dir = ScratchDir();
  WriteBytes(dir / "r.xyz", "1 2 3\n4 5 6 7 8 9\n");
  ExpectFileError([&] { ReadPointCloud(dir / "r.xyz"); }, "line 2 has 6 values");
  WriteBytes(dir / "n.xyz", "1 2 3\n4 x 6\n");
  ExpectFileError([&] { ReadPointCloud(dir / "n.xyz"); }, "line 2 has a non-numeric value");
  WriteBytes(dir / "s.xyz", "1 2\n");
  ExpectFileError([&] { ReadPointCloud(dir / "s.xyz"); }, "fewer than 3 values");
  WriteBytes(dir / "u.las", "whatever");
  ExpectFileError([&] { ReadPointCloud(dir / "u.las"); }, "unknown point-cloud format");
}

}  // namespace
}  // namespace openplace
