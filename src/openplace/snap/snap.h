#pragma once
// The Snap stage: snapshots of every room of a building from cameras inside it.
#include <filesystem>
#include <functional>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/io/point_cloud.h"
#include "openplace/snap/cameras.h"
#include "openplace/snap/render.h"
#include "openplace/util/logging.h"

namespace openplace {

struct SnapOptions {
  CameraPlacementOptions cameras;
  RenderOptions render;
  double room_margin_m = 0.3;   // the room polygon grown by this (a wall's thickness) selects its points
  double z_margin_m = 0.15;     // points this far below the floor or above the ceiling still count
  bool remove_outliers = true;  // drop isolated points before rendering (RemoveSparsePoints)
  int threads = 0;              // 0 = all cores
  ProgressCallback progress;
  void Check() const;
};

struct RoomSnapshots {
  int room_id = 0;
  int floor = 0;
  RoomCameras cameras;
  std::vector<View> views;  // one per camera, same order
  size_t points = 0;        // points rendered
  double point_spacing_m = 0;
  std::vector<Eigen::Vector3f> positions;  // those points (for obstacle tests such as navigation goals)
};

// The points of one room: inside its polygon grown by room_margin_m, between
// its floor's z_floor and z_ceiling (plus z_margin_m).
class RoomPointIndex {
 public:
  RoomPointIndex(const PointCloud& cloud, const BuildingLayout& layout, double room_margin_m, double z_margin_m);
  RenderPoints Gather(const RoomInfo& room) const;

 private:
  const PointCloud& cloud_;
  const BuildingLayout& layout_;
  double margin_m_, z_margin_m_;
  // Per floor: a 2D bucket grid (CSR) of the point indices of that floor.
  struct FloorBuckets {
    double origin_x = 0, origin_y = 0, cell_m = 0.1;
    int width = 0, height = 0;
    std::vector<uint32_t> start;  // width * height + 1
    std::vector<uint32_t> points;
  };
  std::vector<FloorBuckets> floors_;  // parallel to layout.floors
};

// Snaps every room of `layout` (rooms.json or truth.json), one room at a time:
// `sink` receives each room's snapshots and may keep or drop them, so memory
// holds one room's views at once. Rooms whose floor is missing are skipped
// with a warning through the log sink.
void SnapRooms(const PointCloud& cloud, const BuildingLayout& layout, const SnapOptions& options,
               const std::function<void(RoomSnapshots&&)>& sink);

// room<ID>_view<J>.png (RGB), room<ID>_view<J>_depth.png (16-bit, millimetres
// along the view axis, 0 = no point), room<ID>_view<J>_labels.png (16-bit
// class id, 65535 = no point; only when the cloud has labels). Atomic files.
void WriteSnapshots(const std::filesystem::path& dir, const RoomSnapshots& room);

}  // namespace openplace
