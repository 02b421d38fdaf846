#pragma once
// Where the front ends (the CLI and the Python module) find the data files
// shipped with openplace, which they pass to the library as paths:
// $OPENPLACE_DATA_DIR, then data/ beside the executable or its parent
// directory, share/openplace of an install prefix, then the source tree the
// binary was built from. The library itself reads only the paths it is given.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "openplace/segment/segment.h"

namespace openplace::cli {

std::vector<std::filesystem::path> DataRoots();
// The first root holding `relative` (e.g. "calibration/lexical.json").
std::optional<std::filesystem::path> FindDataFile(const std::filesystem::path& relative);

// calibration/<name>.json: the shipped calibration of a kind of map
// (CalibrationName: "lexical", "lexical-shape").
std::optional<std::filesystem::path> ShippedCalibration(const std::string& name);
// priors/room_shape.json: the room-shape prior.
std::optional<std::filesystem::path> ShippedShapePrior();
// models/region_net/model.safetensors: the region network of the learned
// and fused detectors.
std::optional<std::filesystem::path> ShippedRegionNet();
// Gives options that may use the region network (detector kinds other than
// geometric) the shipped one when none is given.
void UseShippedRegionNet(SegmentOptions& options);
// What rooms of each type hold in the furniture catalogue (synth/catalogue.json):
// per type, the expected count of each object class (the chance of the first
// one times the mean count, times the chance of the object it is grouped with).
RoomContents CatalogueRoomContents();
// Gives options that split open-plan regions (open_plan.enabled) the
// catalogue's room contents when none are given.
void UseCatalogueRoomContents(SegmentOptions& options);

}  // namespace openplace::cli
