// Plain text points: one point a line, `x y z [r g b]` (also `x y z r g b
// label`), separated by whitespace or commas; '#' and '//' lines are comments
// and a first line that is not numeric is taken as a column header. Colours
// are 0..255, or 0..1 when no colour value in the file exceeds 1.
#include <string>
#include <vector>

#include "openplace/io/byte_stream.h"
#include "openplace/io/readers.h"
#include "openplace/io/scalar.h"

namespace openplace {

PointCloud ReadXyz(const std::filesystem::path& path, const ReadOptions& options, ReadReport* report) {
  ByteStream in(path.string());
  PointCloud cloud;
  io_internal::AxisRecenter recenter{options.recenter_beyond};
  std::vector<std::array<float, 3>> raw_colors;
  float max_color = 0;
  int columns = -1;
  uint64_t line_no = 0;
  std::string_view line;
  double values[8];
  while (in.ReadLine(line)) {
    ++line_no;
    size_t i = 0;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i == line.size() || line[i] == '#' || line.compare(i, 2, "//") == 0) continue;
    int n = 0;
    bool numeric = true;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == ';')) ++i;
      if (i == line.size()) break;
      const size_t s = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != ',' && line[i] != ';') ++i;
      const auto v = io_internal::ParseNumber(line.substr(s, i - s));
      if (!v) {
        numeric = false;
        break;
      }
      if (n < 8) values[n] = *v;
      ++n;
    }
    if (!numeric) {
      if (cloud.empty() && columns < 0) continue;  // a header row
      in.Fail("line " + std::to_string(line_no) + " has a non-numeric value");
    }
    if (columns < 0) {
      if (n < 3) in.Fail("line " + std::to_string(line_no) + " has fewer than 3 values (x y z)");
      columns = n;
      if (columns >= 6) cloud.colors.reserve(1024);
    }
    if (n != columns) {
      in.Fail("line " + std::to_string(line_no) + " has " + std::to_string(n) + " values, the first point had " +
              std::to_string(columns));
    }
    if (cloud.size() >= options.max_points)
      in.Fail("more points than the limit of " + std::to_string(options.max_points));
    cloud.positions.emplace_back(recenter.Apply(0, values[0]), recenter.Apply(1, values[1]),
                                 recenter.Apply(2, values[2]));
    if (columns >= 6) {
      raw_colors.push_back(
          {static_cast<float>(values[3]), static_cast<float>(values[4]), static_cast<float>(values[5])});
      for (int c = 3; c < 6; ++c) max_color = std::max(max_color, static_cast<float>(values[c]));
    }
    if (columns >= 7) cloud.labels.push_back(io_internal::ToInt32{}(values[6]));
  }
  if (columns >= 6) {
    const bool unit = max_color <= 1.0f;
    cloud.colors.resize(raw_colors.size());
    for (size_t k = 0; k < raw_colors.size(); ++k) {
      auto channel = [&](float v) {
        return unit ? io_internal::ToColor{}(v) : io_internal::ToColor{}(static_cast<int>(std::lround(v)));
      };
      cloud.colors[k] = {channel(raw_colors[k][0]), channel(raw_colors[k][1]), channel(raw_colors[k][2])};
    }
  }
  if (report) {
    report->format = "xyz text";
    const char* names[] = {"x", "y", "z", "red", "green", "blue", "label"};
    for (int c = 0; c < std::min(columns, 7); ++c) report->properties.push_back(names[c]);
    report->vertex_count = cloud.size();
    if (columns >= 7) report->label_property = "label (column 7)";
  }
  cloud.offset = Eigen::Vector3d(recenter.offset[0], recenter.offset[1], recenter.offset[2]);
  DropNonFiniteAndWarn(cloud, path.string(), report);
  return cloud;
}

}  // namespace openplace
