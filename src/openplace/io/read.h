#pragma once
// One entry point for every point-cloud and mesh format the project reads.
#include <filesystem>
#include <map>
#include <string>

#include "openplace/io/point_cloud.h"
#include "openplace/io/read_options.h"

namespace openplace {

// Reads .ply, .pcd, .xyz/.txt/.csv/.pts by extension (a PLY or PCD magic line
// wins over the extension). Class names come from the label sidecar when
// present. Throws FileError naming the file and the problem.
PointCloud ReadPointCloud(const std::filesystem::path& path, const ReadOptions& options = {},
                          ReadReport* report = nullptr);

// The class-name sidecar of a scan: `<dir>/<stem>.labels.json`, else
// `<path>.labels.json`; empty path when neither exists.
std::filesystem::path LabelSidecarPath(const std::filesystem::path& scan_path);
// Parses {"0": "wall", "7": "bed", ...}; throws FileError on bad JSON or keys.
std::map<int32_t, std::string> ReadClassNames(const std::filesystem::path& sidecar);
void WriteClassNames(const std::filesystem::path& sidecar, const std::map<int32_t, std::string>& names);

}  // namespace openplace
