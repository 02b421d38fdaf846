#pragma once
// Internal: the per-format readers behind ReadPointCloud (see read.h).
#include <filesystem>
#include <string>

#include "openplace/io/point_cloud.h"
#include "openplace/io/read_options.h"

namespace openplace {

PointCloud ReadPcd(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report);
PointCloud ReadXyz(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report);

// Drops points with NaN/Inf coordinates, counts them in the report and logs
// one warning naming the file.
void DropNonFiniteAndWarn(PointCloud& cloud, const std::string& path, ReadReport* report);

}  // namespace openplace
