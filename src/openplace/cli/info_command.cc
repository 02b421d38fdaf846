#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/io/read.h"

namespace openplace::cli {

int RunInfo(const InfoCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  ReadReport report;
  ReadOptions read;
  const PointCloud cloud = ReadPointCloud(options.input, read, &report);
  const Bounds3 b = ComputeBounds(cloud);
  std::map<int32_t, size_t> histogram;
  for (int32_t l : cloud.labels) ++histogram[l];
  auto name_of = [&](int32_t label) {
    const auto it = cloud.class_names.find(label);
    return it == cloud.class_names.end() ? std::string() : it->second;
  };
  if (options.json) {
    nlohmann::ordered_json j;
    j["file"] = options.input.string();
    j["format"] = report.format;
    j["points"] = cloud.size();
    j["declared_vertices"] = report.vertex_count;
    j["faces"] = report.face_count;
    j["sampled_from_mesh"] = report.sampled_from_mesh;
    j["dropped_nonfinite"] = report.dropped_nonfinite;
    j["bounds"] = {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
    j["properties"] = report.properties;
    j["has_colors"] = cloud.has_colors();
    j["label_property"] = report.label_property;
    nlohmann::ordered_json labels = nlohmann::ordered_json::array();
    for (const auto& [label, n] : histogram) labels.push_back({{"id", label}, {"name", name_of(label)}, {"points", n}});
    j["labels"] = labels;
    out << j.dump(2) << "\n";
    return 0;
  }
  out << "file: " << options.input.string() << "\n";
  out << "format: " << report.format << "\n";
  out << "points: " << cloud.size();
  if (report.sampled_from_mesh) out << " (sampled from " << report.face_count << " triangles)";
  if (report.dropped_nonfinite) out << " (" << report.dropped_nonfinite << " non-finite dropped)";
  out << "\n";
  out << std::fixed << std::setprecision(3);
  out << "bounds: [" << b.min.x() << ", " << b.min.y() << ", " << b.min.z() << "] to [" << b.max.x() << ", "
      << b.max.y() << ", " << b.max.z() << "]\n";
  out << "size: " << (b.max - b.min).x() << " x " << (b.max - b.min).y() << " x " << (b.max - b.min).z() << " m\n";
  out.unsetf(std::ios::floatfield);
  out << "properties:";
  for (const std::string& p : report.properties) out << " " << p;
  out << "\n";
  if (!histogram.empty()) {
    out << "labels (" << report.label_property
        << (report.label_sidecar.empty() ? "" : ", names from " + report.label_sidecar) << "):\n";
    for (const auto& [label, n] : histogram) {
      out << "  " << std::setw(6) << label << "  " << std::setw(10) << n << "  " << std::fixed << std::setprecision(2)
          << std::setw(6) << 100.0 * n / cloud.size() << "%  " << name_of(label) << "\n";
      out.unsetf(std::ios::floatfield);
    }
  }
  (void)flags;
  return 0;
}

Runner RegisterInfo(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<InfoCommandOptions>();
  app.add_option("FILE", options->input, "Point cloud or mesh (.ply, .pcd, .xyz)")->required();
  app.add_flag("--json", options->json, "Print one JSON object");
  return [options, &flags]() { return RunInfo(*options, flags, std::cout); };
}

}  // namespace openplace::cli
