#pragma once
// PLY (Stanford polygon format) reading and writing.
// Reading: ascii, binary_little_endian and binary_big_endian; every scalar
// type under both spellings (char/int8 ... double/float64); vertex x y z
// required; red green blue (uchar, or float in 0..1), a semantic label
// (`label`, `category_id`, `class`, `semantic`) and `instance` optional;
// faces (any list property) triangulated as fans; other properties and
// elements skipped.
#include <filesystem>

#include "openplace/io/point_cloud.h"
#include "openplace/io/read_options.h"

namespace openplace {

struct TriangleMesh;

// Reads vertices and, when present, faces. Throws FileError naming the file
// and the problem; NaN/Inf vertices of a point cloud are dropped and counted.
PointCloud ReadPly(const std::filesystem::path& path, const ReadOptions& options = {}, ReadReport* report = nullptr);

struct PlyWriteOptions {
  bool binary = true;  // binary_little_endian, else ascii
};

// Writes x y z (float32), then red green blue (uchar), label and instance
// (int32) when the cloud has them. Atomic: temporary file, then rename.
void WritePly(const std::filesystem::path& path, const PointCloud& cloud, const PlyWriteOptions& options = {});

}  // namespace openplace
