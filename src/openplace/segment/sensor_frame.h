#pragma once
// The frame a scan was written in: which axis is up and what the unit is.
// openplace works in metres with z up; sensors and tools write y up (most
// graphics and SLAM tools), millimetres (CAD, some scanners) or centimetres.
// DetectSensorFrame finds both from the scan itself, ApplySensorFrame
// converts the points, and the frame is recorded in rooms.json / map.json so
// that results can be mapped back (see docs/FORMATS.md).
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "openplace/io/point_cloud.h"

namespace openplace {

struct SensorFrameOptions {
  // auto, z, y, x, -z, -y or -x: the input axis that points up. auto finds
  // the axis, not its sign: a y-down camera frame needs -y.
  std::string up = "auto";
  std::string units = "auto";  // auto, m, cm or mm: the input's unit of length
  int sample_points = 400000;  // detection looks at about this many points, evenly spread through the file
  // A horizontal surface (floor, ceiling) holds many points at one height. z
  // stays up unless another axis has at least this many times z's share of
  // points in its two strongest planes.
  double axis_advantage = 1.5;
  void Check() const;
};

struct SensorFrame {
  int up_axis = 2;             // 0 = x, 1 = y, 2 = z of the input
  int up_sign = 1;             // +1: larger values are higher
  double metres_per_unit = 1;  // 1 (m), 0.01 (cm) or 0.001 (mm)
  bool up_detected = false;    // chosen by DetectSensorFrame (false: forced)
  bool units_detected = false;
  double storey_units = 0;    // the floor-to-ceiling distance found, in input units (0: none found)
  bool up_uncertain = false;  // another axis was nearly as plane-like: --up makes sure
  // world (metres, z up) = world_from_input * input; a rotation times the scale.
  Eigen::Matrix3d WorldFromInput() const;
  bool IsIdentity() const { return up_axis == 2 && up_sign == 1 && metres_per_unit == 1; }
  std::string UpName() const;     // "z", "-y", ...
  std::string UnitsName() const;  // "m", "cm", "mm"
  // One line for the user: "input frame: y up (detected), millimetres (detected from a storey of 2800 mm)".
  std::string Describe() const;
};

// Throws Error for an option it cannot read.
SensorFrame DetectSensorFrame(const PointCloud& cloud, const SensorFrameOptions& options);

// positions <- WorldFromInput() * positions and offset <- WorldFromInput() *
// offset (nothing when IsIdentity()): afterwards world = positions + offset.
void ApplySensorFrame(PointCloud& cloud, const SensorFrame& frame);

// {"up": "y", "units": "mm", "up_detected": true, "units_detected": true,
//  "world_from_input": [[1,0,0],[0,0,-0.001],[0,0.001,0]]}: how rooms.json's
// metres with z up relate to the input file's coordinates.
nlohmann::json SensorFrameJson(const SensorFrame& frame);

}  // namespace openplace
