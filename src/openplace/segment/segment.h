#pragma once
// `openplace segment`: rooms from a point cloud (floors, maps, regions,
// polygons) or from a 2D occupancy map.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/io/occupancy_map.h"
#include "openplace/io/point_cloud.h"
#include "openplace/segment/doors.h"
#include "openplace/segment/floors.h"
#include "openplace/segment/learned_detector.h"
#include "openplace/segment/maps.h"
#include "openplace/segment/open_plan.h"
#include "openplace/segment/region_detector.h"
#include "openplace/segment/sensor_frame.h"
#include "openplace/util/logging.h"

namespace openplace {

// Which detector finds the rooms (docs/SEGMENTATION.md, "3b. Learned
// detectors", measured): kAuto is fused on point clouds (better on every
// scan set) and geometric on 2D maps (the learned ones lose there), and
// geometric with a warning when the region network is not installed.
enum class DetectorKind { kAuto, kGeometric, kLearned, kFused };
DetectorKind ParseDetectorKind(const std::string& name);  // "auto" | "geometric" | "learned" | "fused"; throws Error
std::string DetectorKindName(DetectorKind kind);

struct SegmentOptions {
  MapOptions maps;
  FloorSplitOptions floors;
  GeometricDetectorOptions detector;
  DetectorKind detector_kind = DetectorKind::kAuto;
  // learned and fused: the region network (a .safetensors file or its
  // directory; the front ends fill in the shipped data/models/region_net).
  // Empty: kAuto falls back to the geometric detector, with a warning, and
  // learned or fused is an Error.
  std::string region_model;
  LearnedDetectorOptions learned;
  // Labelled clouds: open-plan regions split by what they hold (open_plan.h).
  // Empty contents (the default) leave every region whole; the front ends
  // fill in the furniture catalogue's.
  RoomContents room_contents;
  OpenPlanOptions open_plan;
  DoorDetectionOptions doors;         // 3D: doors where lintels cross walls (doors.h)
  double polygon_tolerance_m = 0.05;  // Douglas-Peucker tolerance of room outlines
  // 2D maps replace detector.door_contrast_m with this: their walls are exact
  // (no closing, no scan noise), so a smaller widening beside a neck already
  // marks a door. Chosen on the 13 ipa maps (no held-out set): mIoU 0.849 ->
  // 0.866 empty, 0.798 -> 0.809 furnished, F1@.5 0.875 -> 0.863 / 0.845 -> 0.818.
  double map_door_contrast_m = 0.05;
  // 2D maps close wall gaps up to this width (detector.wall_gap_max_m; 3D
  // keeps the detector's value): doors are gaps in drawn wall lines.
  double map_wall_gap_m = 2.4;
  // The frame the cloud was converted from (ApplySensorFrame), recorded in
  // rooms.json's metadata as "input_frame".
  SensorFrame input_frame;
  // Floors segmented at once, each on its own thread (0: one per core). The
  // detector's Detect is then called concurrently: a caller's own detector
  // must allow that, or pass 1.
  int threads = 0;
  ProgressCallback progress;
  void Check() const;
};

struct FloorSegmentation {
  FloorMaps maps;
  LabelGrid rooms;           // global room ids, 0 = none
  Grid<uint8_t> free_space;  // what the detector segmented
};

struct Segmentation {
  BuildingLayout layout;  // floors (with grids) and rooms (polygons, scores)
  std::vector<FloorSegmentation> floors;
  FloorSplit split;
  bool from_2d_map = false;
  // The cloud's offset (PointCloud::offset): the layout is relative to it in
  // memory; rooms.json gets it in the input's coordinates (layout + offset_m).
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  std::vector<std::string> notes;  // assumptions and expected outcomes ("no room found")
  // What the user should see even with --quiet: a fallback that may cost
  // quality (also listed in notes and in rooms.json's metadata).
  std::vector<std::string> warnings;
};

// The doors of rooms given rather than segmented (build --rooms): the
// cloud's floors and lintel maps as SegmentPointCloud makes them, each room
// (in the cloud's frame, RoomInfo::floor counted from the lowest floor)
// drawn on its floor's grid, then DetectDoors and DetectOpenConnections.
// std::nullopt for a tilted cloud (the rooms would not lie on the leveled grid).
std::optional<std::vector<DoorInfo>> DetectDoorsOfRooms(const PointCloud& cloud, const BuildingLayout& rooms,
                                                        const SegmentOptions& options);

// Replaces the doors and open connections `rooms` (in the cloud's frame)
// lists with those DetectDoorsOfRooms finds in the scan, and sets
// metadata.openings = "lintels". False for a tilted cloud: the rooms are
// then left without doors and without a claim to know them.
bool ReplaceDoorsOfRooms(const PointCloud& cloud, BuildingLayout& rooms, const SegmentOptions& options);

// Rooms given in the input's coordinates (rooms.json, truth.json) with their
// doors found in the scan (ReplaceDoorsOfRooms): what a segmentation of the
// scan would say about those rooms' openings. A tilted cloud keeps the rooms
// without doors, with a warning.
Segmentation FindDoorsOfRooms(const PointCloud& cloud, BuildingLayout rooms, const SegmentOptions& options);

// The detector defaults to the one options.detector_kind names (the
// geometric one with options.detector; for 2D maps adjusted as the options
// above say). Throws FileError when a learned kind's network is missing.
Segmentation SegmentPointCloud(const PointCloud& cloud, const SegmentOptions& options,
                               const RegionDetector* detector = nullptr);
Segmentation SegmentOccupancyMap(const OccupancyMap& map, const SegmentOptions& options,
                                 const RegionDetector* detector = nullptr);

// Maps of a 2D occupancy map, on a grid aligned pixel for pixel with it.
FloorMaps OccupancyFloorMaps(const OccupancyMap& map);

// rooms.json, floor<K>_rooms.png (16-bit ids: data, not a picture),
// _density.png and _border.png (point clouds only), _combined.png, _free.png
// and _overlay.png (see overlay.h). The folder is replaced as a whole
// (ReplaceDirectory, marker rooms.json): nothing of an earlier run remains.
void WriteSegmentation(const std::filesystem::path& dir, const Segmentation& segmentation);

// The overlay picture of one floor with `labels` per room id (overlay.h).
Image8 FloorOverlay(const FloorSegmentation& floor, const std::map<int, std::string>& labels);

// One floor's pictures into `dir`; `labels` are the overlay's room labels.
void WriteFloorPictures(const std::filesystem::path& dir, const FloorSegmentation& floor, bool from_2d_map,
                        const std::map<int, std::string>& labels);

// Grid <-> image: image row 0 is the grid's highest row.
Image16 LabelsToImage(const LabelGrid& labels);
// A floor's occupancy as ROS map_server reads a trinary map: free space 254,
// occupied (inside the floor's footprint, not free) 0, unknown 205; first row
// = highest y.
Image8 OccupancyImage(const FloorSegmentation& floor);
LabelGrid ImageToLabels(const Image16& image, const GridSpec& spec);

}  // namespace openplace
