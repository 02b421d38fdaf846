#pragma once
// Where Snap puts its cameras in a room (paper Eq. 4).
#include <functional>
#include <vector>

#include "openplace/geometry/polygon.h"
#include "openplace/io/view.h"

namespace openplace {

struct CameraPlacementOptions {
  int views = 12;                 // M cameras per room, evenly spaced in angle on the ellipse
  double fov_deg = 90;            // horizontal field of view
  int width = 336, height = 336;  // image size in pixels
  double clearance_m = 0.3;       // a camera keeps this far from the room outline and from any point
  double shrink_step = 0.05;      // a blocked camera moves this fraction of its ray toward the centre per try
  void Check() const;
};

struct RoomCameras {
  std::vector<CameraPose> cameras;
  OrientedRect box;     // minimum-area bounding box of the room polygon
  Vec2 center{0, 0};    // what every camera looks at
  double camera_z = 0;  // mid height between floor and ceiling
  int moved = 0;        // cameras moved inward from the ellipse
  int at_center = 0;    // cameras that found no free place and sit at the centre
};

// `blocked(p)` says whether a camera at p (at camera_z) would sit inside
// furniture or a wall; it may be empty. Eq. (4): camera j at
//   c + (L/2) cos(theta_j) u + (W/2) sin(theta_j) v,  theta_j = 2 pi j / M,
// with c, u, v, L, W the centre, axes and sides of the room's minimum-area box.
RoomCameras PlaceCameras(const Polygon2& room, double z_floor, double z_ceiling,
                         const std::function<bool(const Vec2&)>& blocked, const CameraPlacementOptions& options);

}  // namespace openplace
