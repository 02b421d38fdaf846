#include "openplace/io/read.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>

#include "openplace/io/ply.h"
#include "openplace/io/readers.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"
#include "openplace/util/logging.h"

namespace openplace {
namespace fs = std::filesystem;

void DropNonFiniteAndWarn(PointCloud& cloud, const std::string& path, ReadReport* report) {
  size_t bad = 0;
  for (const Eigen::Vector3f& p : cloud.positions) bad += !p.allFinite();
  if (report) report->dropped_nonfinite = bad;
  if (bad == 0) return;
  std::vector<bool> keep(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) keep[i] = cloud.positions[i].allFinite();
  cloud.Filter(keep);
  Log(LogLevel::kWarning, path, ": dropped ", bad, " points with NaN or infinite coordinates");
}

fs::path LabelSidecarPath(const fs::path& scan_path) {
  fs::path by_stem = scan_path.parent_path() / (scan_path.stem().string() + ".labels.json");
  if (fs::exists(by_stem)) return by_stem;
  fs::path by_name = scan_path;
  by_name += ".labels.json";
  if (fs::exists(by_name)) return by_name;
  return {};
}

std::map<int32_t, std::string> ReadClassNames(const fs::path& sidecar) {
  const std::string text = ReadFileToString(sidecar, 64 << 20);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(sidecar.string(), std::string("invalid JSON: ") + e.what());
  }
  if (!json.is_object()) throw FileError(sidecar.string(), "expected an object {\"id\": \"name\", ...}");
  std::map<int32_t, std::string> names;
  for (auto it = json.begin(); it != json.end(); ++it) {
    const std::string& key = it.key();
    int32_t id = 0;
    const auto [ptr, ec] = std::from_chars(key.data(), key.data() + key.size(), id);
    if (ec != std::errc() || ptr != key.data() + key.size()) {
      throw FileError(sidecar.string(), "key '" + key + "' is not an integer class id");
    }
    if (!it.value().is_string()) throw FileError(sidecar.string(), "class " + key + " has no string name");
    names[id] = it.value().get<std::string>();
  }
  return names;
}

void WriteClassNames(const fs::path& sidecar, const std::map<int32_t, std::string>& names) {
  nlohmann::ordered_json json = nlohmann::ordered_json::object();
  for (const auto& [id, name] : names) json[std::to_string(id)] = name;
  WriteFileAtomically(sidecar, json.dump(2) + "\n");
}

namespace {
std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string SniffMagic(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  in.read(head, sizeof(head));
  const std::string s(head, static_cast<size_t>(in.gcount()));
  if (s.rfind("ply", 0) == 0 && s.size() > 3 && (s[3] == '\n' || s[3] == '\r')) return "ply";
  if (s.rfind("# .PCD", 0) == 0 || s.rfind("VERSION", 0) == 0 || s.rfind("FIELDS", 0) == 0) return "pcd";
  return "";
}
}  // namespace

PointCloud ReadPointCloud(const fs::path& path, const ReadOptions& options, ReadReport* report) {
  options.Check();
  if (!fs::exists(path)) throw FileError(path.string(), "no such file");
  std::string kind = SniffMagic(path);
  const std::string ext = Lower(path.extension().string());
  if (kind.empty()) {
    if (ext == ".ply")
      kind = "ply";
    else if (ext == ".pcd")
      kind = "pcd";
    else if (ext == ".xyz" || ext == ".txt" || ext == ".csv" || ext == ".pts" || ext == ".xyzrgb")
      kind = "xyz";
    else
      throw FileError(path.string(), "unknown point-cloud format (expected .ply, .pcd or .xyz)");
  }
  PointCloud cloud = kind == "ply"   ? ReadPly(path, options, report)
                     : kind == "pcd" ? ReadPcd(path, options, report)
                                     : ReadXyz(path, options, report);
  if (options.read_label_sidecar && cloud.has_labels()) {
    const fs::path sidecar = LabelSidecarPath(path);
    if (!sidecar.empty()) {
      cloud.class_names = ReadClassNames(sidecar);
      if (report) report->label_sidecar = sidecar.string();
    }
  }
  return cloud;
}

}  // namespace openplace
