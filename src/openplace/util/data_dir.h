#pragma once
// Where the data files shipped with openplace (calibrations, priors) are
// found: $OPENPLACE_DATA_DIR, then data/ beside the executable or its parent
// directory, share/openplace of an install prefix, then the source tree the
// binary was built from.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace openplace {

std::vector<std::filesystem::path> DataRoots();
// The first root holding `relative` (e.g. "calibration/lexical.json").
std::optional<std::filesystem::path> FindDataFile(const std::filesystem::path& relative);

}  // namespace openplace
