#include "openplace/io/ply.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "openplace/io/read.h"
#include "openplace/testing/test_util.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"
#include "openplace/util/memory.h"
#include "openplace/util/random.h"

namespace openplace {
namespace {
using testing_util::AppendRaw;
using testing_util::ExpectFileError;
using testing_util::ScratchDir;
using testing_util::WriteBytes;

PointCloud RandomCloud(size_t n, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud;
  for (size_t i = 0; i < n; ++i) {
    cloud.positions.emplace_back(rng.Uniform(-50, 50), rng.Uniform(-50, 50), rng.Uniform(0, 10));
    cloud.colors.push_back({uint8_t(rng.Index(256)), uint8_t(rng.Index(256)), uint8_t(rng.Index(256))});
    cloud.labels.push_back(static_cast<int32_t>(rng.Index(40)));
    cloud.instances.push_back(static_cast<int32_t>(rng.Index(1000)) - 1);
  }
  return cloud;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.instances, b.instances);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.positions[i], b.positions[i]) << i;
}

TEST(Ply, BinaryAndAsciiWriterRoundTrip) {
  const auto dir = ScratchDir();
  // Enough points to span several read blocks of the reader.
  const PointCloud cloud = RandomCloud(300000, 3);
  WritePly(dir / "b.ply", cloud);
  ExpectSameCloud(cloud, ReadPly(dir / "b.ply"));
  const PointCloud small = RandomCloud(500, 4);
  WritePly(dir / "a.ply", small, {.binary = false});
  ExpectSameCloud(small, ReadPly(dir / "a.ply"));
}

TEST(Ply, SurveyCoordinatesFarFromTheOriginKeepTheirPrecision) {
  // A 20 m scan at (1e6, 2e6, 300) m with millimetre detail, as float64
  // (binary PLY, ascii PLY and XYZ text): read re-centred in double, so the
  // float positions keep the millimetres that float32 at 1e6 (steps of
  // 6 cm) would lose.
  const std::filesystem::path dir = testing_util::ScratchDir();
  Rng rng(8);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 500; ++i) {
    points.emplace_back(1e6 + 0.4 + rng.Uniform(0, 20), 2e6 - 0.3 + rng.Uniform(0, 20), 300 + rng.Uniform(0, 3));
  }
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 500\nproperty double x\nproperty double y\n"
      "property double z\nend_header\n";
  std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 500\nproperty double x\nproperty double y\nproperty double "
      "z\nend_header\n";
  std::string xyz;
  for (const Eigen::Vector3d& p : points) {
    binary.append(reinterpret_cast<const char*>(p.data()), 24);
    char line[128];
    std::snprintf(line, sizeof line, "%.4f %.4f %.4f\n", p.x(), p.y(), p.z());
    ascii += line;
    xyz += line;
  }
  testing_util::WriteBytes(dir / "b.ply", binary);
  testing_util::WriteBytes(dir / "a.ply", ascii);
  testing_util::WriteBytes(dir / "c.xyz", xyz);
  for (const char* name : {"b.ply", "a.ply", "c.xyz"}) {
    const PointCloud cloud = ReadPointCloud(dir / name);
    ASSERT_EQ(cloud.size(), points.size()) << name;
    EXPECT_EQ(cloud.offset, Eigen::Vector3d(std::round(points[0].x()), std::round(points[0].y()), 0.0)) << name;
    double worst = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      worst = std::max(worst, (cloud.positions[i].cast<double>() + cloud.offset - points[i]).norm());
    }
    EXPECT_LT(worst, 2e-4) << name;  // float32 near 20 m: 2 microns; the text has 0.1 mm
  }
  // The same points in float32: re-centred too, with a warning that says
  // how coarse float32 is there (0.125 between 2^20 and 2^21, where the
  // largest offset, 2 x 10^6, lies).
  PointCloud single;
  for (const Eigen::Vector3d& p : points) single.positions.push_back(p.cast<float>());
  WritePly(dir / "f.ply", single);
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, std::string_view text) {
    if (level == LogLevel::kWarning) warnings.emplace_back(text);
  });
  const PointCloud f = ReadPointCloud(dir / "f.ply");
  SetLogSink(nullptr);
  EXPECT_FALSE(f.offset.isZero());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("float32, whose step there is 0.125"), std::string::npos) << warnings[0];
  // Near the origin nothing moves.
  ReadOptions never;
  never.recenter_beyond = 1e12;
  EXPECT_TRUE(ReadPointCloud(dir / "b.ply", never).offset.isZero());
  // Appending clouds with different offsets keeps every point where it is.
  PointCloud a = ReadPointCloud(dir / "b.ply"), b;
  b.positions = {Eigen::Vector3f(1, 2, 3)};
  a.Append(b);
  EXPECT_LT((a.positions.back().cast<double>() + a.offset - Eigen::Vector3d(1, 2, 3)).norm(), 0.2);
}

TEST(Ply, AHugeTriangleOrAHugeVertexCountIsRefusedByTheMemoryBudget) {
  // A 200-byte mesh with one 1.5 km triangle would be sampled into ~5e8
  // points (5.8 GB); a binary header may declare more vertices than memory
  // holds. Both are errors naming the work before anything is allocated.
  const std::filesystem::path dir = testing_util::ScratchDir();
  testing_util::WriteBytes(
      dir / "mesh.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1549 0 0\n0 1549 0\n3 0 1 2\n");
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  testing_util::WriteBytes(dir / "many.ply", header + std::string(4000000 * 12, '\0'));
  SetMemoryBudgetBytes(20'000'000);
  testing_util::ExpectFileError([&] { ReadPointCloud(dir / "mesh.ply"); }, "sampling the mesh");
  testing_util::ExpectFileError([&] { ReadPointCloud(dir / "many.ply"); },
                                "reading 4000000 vertices would need 0.05 GB");
  SetMemoryBudgetBytes(0);
  EXPECT_EQ(ReadPointCloud(dir / "many.ply").size(), 4000000u);
}

TEST(Ply, PositionsOnlyCloudHasNoAttributes) {
  const auto dir = ScratchDir();
  PointCloud cloud;
  cloud.positions = {{1, 2, 3}, {4, 5, 6}};
  WritePly(dir / "p.ply", cloud);
  ReadReport report;
  const PointCloud back = ReadPly(dir / "p.ply", {}, &report);
  EXPECT_EQ(back.size(), 2u);
  EXPECT_FALSE(back.has_colors());
  EXPECT_FALSE(back.has_labels());
  EXPECT_EQ(report.format, "ply binary_little_endian");
}

// A big-endian file with doubles, float colours, an ushort category_id,
// an unknown property and an extra element before the vertices.
TEST(Ply, BigEndianMixedTypesAndSkippedElements) {
  const auto dir = ScratchDir();
  std::string f =
      "ply\nformat binary_big_endian 1.0\ncomment test\n"
      "element camera 1\nproperty list uchar int ids\nproperty float focal\n"
      "element vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
      "property float intensity\nproperty float red\nproperty float green\nproperty float blue\n"
      "property ushort category_id\nproperty int16 instance\nend_header\n";
  AppendRaw<uint8_t>(f, 2, true);
  AppendRaw<int32_t>(f, 7, true);
  AppendRaw<int32_t>(f, 8, true);
  AppendRaw<float>(f, 35.0f, true);
  const double xyz[2][3] = {{1.5, -2.25, 3.0}, {1e3, 0.125, -7}};
  for (int i = 0; i < 2; ++i) {
    for (double v : xyz[i]) AppendRaw<double>(f, v, true);
    AppendRaw<float>(f, 0.7f, true);
    AppendRaw<float>(f, i == 0 ? 1.0f : 0.0f, true);
    AppendRaw<float>(f, 0.5f, true);
    AppendRaw<float>(f, 2.0f, true);  // clamps to 255
    AppendRaw<uint16_t>(f, static_cast<uint16_t>(40000 + i), true);
    AppendRaw<int16_t>(f, static_cast<int16_t>(-3 + i), true);
  }
  WriteBytes(dir / "be.ply", f);
  ReadReport report;
  const PointCloud c = ReadPly(dir / "be.ply", {}, &report);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.positions[0], Eigen::Vector3f(1.5f, -2.25f, 3.0f));
  EXPECT_EQ(c.positions[1], Eigen::Vector3f(1000.f, 0.125f, -7.f));
  EXPECT_EQ(c.colors[0], (Rgb8{255, 128, 255}));
  EXPECT_EQ(c.colors[1], (Rgb8{0, 128, 255}));
  EXPECT_EQ(c.labels, (std::vector<int32_t>{40000, 40001}));
  EXPECT_EQ(c.instances, (std::vector<int32_t>{-3, -2}));
  EXPECT_EQ(report.label_property, "category_id");
  EXPECT_EQ(report.format, "ply binary_big_endian");
}

TEST(Ply, AnElementWithoutPropertiesAndAHugeCountIsSkippedAtOnce) {
  // It made SkipElement loop 1e15 times doing nothing.
  const auto dir = ScratchDir();
  std::string f =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "element junk 1000000000000000\nend_header\n";
  for (const float v : {1.0f, 2.0f, 3.0f}) AppendRaw<float>(f, v);
  WriteBytes(dir / "junk.ply", f);
  const PointCloud c = ReadPly(dir / "junk.ply", {});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.positions[0], Eigen::Vector3f(1, 2, 3));
}

TEST(Ply, EveryScalarTypeSpellingDecodes) {
  const auto dir = ScratchDir();
  const char* names[] = {"char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
                         "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  for (const char* name : names) {
    const std::string t = name;
    std::string f = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty " + t + " x\nproperty " + t +
                    " y\nproperty " + t + " z\nproperty " + t + " semantic\nend_header\n";
    for (int v : {3, 100, 7, 12}) {
      if (t == "char" || t == "int8")
        AppendRaw<int8_t>(f, int8_t(v));
      else if (t == "uchar" || t == "uint8")
        AppendRaw<uint8_t>(f, uint8_t(v));
      else if (t == "short" || t == "int16")
        AppendRaw<int16_t>(f, int16_t(v));
      else if (t == "ushort" || t == "uint16")
        AppendRaw<uint16_t>(f, uint16_t(v));
      else if (t == "int" || t == "int32")
        AppendRaw<int32_t>(f, v);
      else if (t == "uint" || t == "uint32")
        AppendRaw<uint32_t>(f, uint32_t(v));
      else if (t == "float" || t == "float32")
        AppendRaw<float>(f, float(v));
      else
        AppendRaw<double>(f, double(v));
    }
    WriteBytes(dir / (t + ".ply"), f);
    const PointCloud c = ReadPly(dir / (t + ".ply"));
    ASSERT_EQ(c.size(), 1u) << t;
    EXPECT_EQ(c.positions[0], Eigen::Vector3f(3, 100, 7)) << t;
    EXPECT_EQ(c.labels[0], 12) << t;
  }
}

TEST(Ply, AsciiWithCommentsListsAndUcharColours) {
  const auto dir = ScratchDir();
  WriteBytes(dir / "a.ply",
             "ply\r\nformat ascii 1.0\r\ncomment hi\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\n"
             "property float z\r\nproperty list uchar float extra\r\nproperty uchar red\r\nproperty uchar green\r\n"
             "property uchar blue\r\nproperty int label\r\nend_header\r\n"
             "0 0 0 2 9 9 10 20 30 5\r\n1 0 0 0 40 50 60 6\r\n  0 1 0.5e1 1 7 70 80 90 -1\r\n");
  const PointCloud c = ReadPly(dir / "a.ply");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.positions[2], Eigen::Vector3f(0, 1, 5));
  EXPECT_EQ(c.colors[1], (Rgb8{40, 50, 60}));
  EXPECT_EQ(c.labels, (std::vector<int32_t>{5, 6, -1}));
}

std::string SquareMesh(bool binary) {
  // Unit square in the z = 0 plane as two triangles, face labels 3 and 4
  // (one quad and a degenerate-safe triangulation check: a quad face).
  std::string f = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                  " 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                  "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                  "element face 2\nproperty list uchar int vertex_indices\nproperty int label\nend_header\n";
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  if (!binary) {
    for (auto& p : v) f += std::to_string(p[0]) + " " + std::to_string(p[1]) + " 0 200 100 0\n";
    f += "3 0 1 2 3\n3 0 2 3 4\n";
    return f;
  }
  for (auto& p : v) {
    for (float x : p) AppendRaw<float>(f, x);
    AppendRaw<uint8_t>(f, 200);
    AppendRaw<uint8_t>(f, 100);
    AppendRaw<uint8_t>(f, 0);
  }
  for (int t = 0; t < 2; ++t) {
    AppendRaw<uint8_t>(f, 3);
    AppendRaw<int32_t>(f, 0);
    AppendRaw<int32_t>(f, t == 0 ? 1 : 2);
    AppendRaw<int32_t>(f, t == 0 ? 2 : 3);
    AppendRaw<int32_t>(f, 3 + t);
  }
  return f;
}

TEST(Ply, MeshIsSampledByAreaWithFaceLabels) {
  const auto dir = ScratchDir();
  for (bool binary : {true, false}) {
    WriteBytes(dir / "m.ply", SquareMesh(binary));
    ReadOptions options;
    options.mesh_sample_density_per_m2 = 20000;
    ReadReport report;
    const PointCloud c = ReadPly(dir / "m.ply", options, &report);
    EXPECT_TRUE(report.sampled_from_mesh);
    EXPECT_EQ(report.face_count, 2u);
    // floor(A * d + u) per triangle: within one point of the area times density.
    EXPECT_NEAR(static_cast<double>(c.size()), 20000.0, 2.0);
    size_t below_diagonal = 0, label3 = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      const auto& p = c.positions[i];
      ASSERT_GE(p.x(), -1e-6f);
      ASSERT_LE(p.x(), 1 + 1e-6f);
      ASSERT_GE(p.y(), -1e-6f);
      ASSERT_LE(p.y(), 1 + 1e-6f);
      // Triangle (0,1,2) is below the diagonal y = x and carries label 3.
      const bool below = p.y() < p.x();
      below_diagonal += below;
      label3 += c.labels[i] == 3;
      if (std::abs(p.y() - p.x()) > 1e-4f) {
        EXPECT_EQ(c.labels[i], below ? 3 : 4);
      }
      EXPECT_EQ(c.colors[i], (Rgb8{200, 100, 0}));
    }
    EXPECT_NEAR(static_cast<double>(below_diagonal) / c.size(), 0.5, 0.02);
    EXPECT_EQ(label3, below_diagonal);
    // Without sampling, the vertices are the points.
    options.sample_meshes = false;
    EXPECT_EQ(ReadPly(dir / "m.ply", options).size(), 4u);
  }
}

std::string BinaryHeader(const std::string& count,
                         const std::string& props = "property float x\nproperty float y\nproperty float z\n") {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + count + "\n" + props + "end_header\n";
}

TEST(Ply, DataPastTheDeclaredElementsIsReported) {
  const std::filesystem::path dir = testing_util::ScratchDir();
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  testing_util::WriteBytes(dir / "extra.ply", header + "1 2 3\n4 5 6\n7 8 9\n");
  testing_util::WriteBytes(dir / "blank.ply", header + "1 2 3\n4 5 6\n\n  \n");
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, std::string_view text) {
    if (level == LogLevel::kWarning) warnings.emplace_back(text);
  });
  EXPECT_EQ(ReadPointCloud(dir / "extra.ply").size(), 2u);
  EXPECT_EQ(ReadPointCloud(dir / "blank.ply").size(), 2u);
  SetLogSink(nullptr);
  ASSERT_EQ(warnings.size(), 1u);  // trailing blank lines are no data
  EXPECT_NE(warnings[0].find("extra.ply: 6 bytes after the elements the header declares are ignored"),
            std::string::npos)
      << warnings[0];
}

TEST(Ply, LyingOrBrokenHeadersGiveClearErrors) {
  const auto dir = ScratchDir();
  auto expect = [&](const std::string& name, const std::string& bytes, const std::string& needle) {
    WriteBytes(dir / name, bytes);
    ExpectFileError([&] { ReadPly(dir / name); }, needle);
    ExpectFileError([&] { ReadPly(dir / name); }, name);  // the message names the file
  };
  std::string three_points;
  for (int i = 0; i < 9; ++i) AppendRaw<float>(three_points, float(i));
  expect("more.ply", BinaryHeader("1000000") + three_points, "header declares 1000000 vertex");
  expect("huge.ply", BinaryHeader("999999999999999") + three_points, "header declares");
  expect("negative.ply", BinaryHeader("-5") + three_points, "invalid count");
  expect("fraction.ply", BinaryHeader("2.5") + three_points, "invalid count");
  expect("format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n", "unknown PLY format");
  expect("noxyz.ply", BinaryHeader("3", "property float x\nproperty float y\n") + three_points, "lacks an x, y or z");
  expect("truncated.ply", BinaryHeader("3") + three_points.substr(0, 30), "truncated");
  expect("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header");
  expect("magic.ply", "PLY?\n", "not a PLY file");
  expect("empty.ply", "", "not a PLY file");
  expect("type.ply", BinaryHeader("1", "property float128 x\n"), "unknown property type");
  expect("ascii_short.ply",
         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
         "1 2 3\n4 5 6\n7       8\n",
         "vertex 2 has fewer values than the header declares");
  // One value too many on a line no longer shifts every later point.
  expect("ascii_long.ply",
         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
         "1 2 3\n4 5 6 9\n7 8 9\n",
         "vertex 1 has more values than the header declares");
  expect("ascii_missing_line.ply",
         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
         "1 2 3\n4 5 6\n",
         "header declares 3 vertex records");
  expect("ascii_bad.ply",
         "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
         "1 2 3\n4 five 6\n",
         "bad number 'five'");
  std::string face_file =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  expect("face.ply", face_file, "refers to vertex 7");
  ExpectFileError([&] { ReadPly(dir / "does_not_exist.ply"); }, "cannot open");
}

TEST(Ply, NonFinitePointsAreDroppedAndCounted) {
  const auto dir = ScratchDir();
  std::string f = BinaryHeader("4");
  const float nan = std::nanf(""), inf = INFINITY;
  const float pts[4][3] = {{1, 2, 3}, {nan, 0, 0}, {0, inf, 0}, {4, 5, 6}};
  for (auto& p : pts)
    for (float v : p) AppendRaw<float>(f, v);
  WriteBytes(dir / "nan.ply", f);
  ReadReport report;
  const PointCloud c = ReadPly(dir / "nan.ply", {}, &report);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(report.dropped_nonfinite, 2u);
  EXPECT_EQ(c.positions[1], Eigen::Vector3f(4, 5, 6));
}

TEST(Ply, LabelSidecarNamesClasses) {
  const auto dir = ScratchDir();
  PointCloud cloud = RandomCloud(10, 1);
  WritePly(dir / "scan.ply", cloud);
  WriteClassNames(dir / "scan.labels.json", {{0, "wall"}, {7, "bed"}});
  const PointCloud c = ReadPointCloud(dir / "scan.ply");
  EXPECT_EQ(c.class_names.at(7), "bed");
  testing_util::WriteBytes(dir / "scan.labels.json", "{\"x\": \"bed\"}");
  ExpectFileError([&] { ReadPointCloud(dir / "scan.ply"); }, "not an integer class id");
}

}  // namespace
}  // namespace openplace
