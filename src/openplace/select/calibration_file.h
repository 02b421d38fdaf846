#pragma once
// calibration.json: writing, reading and checking it against a map, and the
// shipped calibrations (docs/FORMATS.md).
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "openplace/select/calibration.h"

namespace openplace {

// A number as calibration files store it: rounded to 1e-9, null for infinity.
nlohmann::json CalibrationNumber(double value);

// calibration.json, atomically.
void WriteCalibration(const std::filesystem::path& path, const Calibration& calibration);
Calibration ReadCalibration(const std::filesystem::path& path);  // throws FileError

// The name of the shipped calibration for a map: the encoder's name, with
// "-shape" when its rooms are typed by shape alone ("lexical", "lexical-shape").
std::string CalibrationName(const BuildingMap& map);
// Throws FileError (naming `path`) when the calibration was made for maps
// typed another way, with another shape prior or another encoder.
void CheckCalibrationFits(const Calibration& calibration, const BuildingMap& map, const std::string& path);

}  // namespace openplace
