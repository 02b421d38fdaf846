#pragma once
// `floor<K>_overlay.png`: the picture a person reads to check a
// segmentation. Rooms in distinct light colours with darker outlines, the
// map's walls and obstacles in grey on top, each room labelled with its id
// (and its type when one is given), a scale bar in metres and the floor's
// name. Upscaled so that the long side has at least `min_long_side_px`
// pixels (downscaled, keeping every wall, past `max_long_side_px`).
#include <map>
#include <string>
#include <vector>

#include "openplace/io/layout.h"
#include "openplace/io/png.h"
#include "openplace/segment/grid.h"
#include "openplace/segment/maps.h"

namespace openplace {

struct OverlayOptions {
  int min_long_side_px = 800;   // small grids are upscaled by whole pixels to at least this
  int max_long_side_px = 4000;  // larger grids are downscaled by whole cells to at most this
  double wall_density = 0.2;    // G_den at or above this is drawn as a wall (as the detector reads it)
  void Check() const;
};

// What one floor's picture shows. `rooms` has the global room ids per cell;
// `labels` the text per room id (its id, or "id type").
struct OverlayInput {
  const FloorMaps* maps = nullptr;
  const LabelGrid* rooms = nullptr;
  std::map<int, std::string> labels;
  std::string title;  // e.g. "floor 0"
};

Image8 RenderOverlay(const OverlayInput& input, const OverlayOptions& options = {});

// The room labels of a layout's floor: "<id>" or "<id> <type>" where a type
// is given (types whose name is "room" or empty are left out).
std::map<int, std::string> RoomLabels(const BuildingLayout& layout, int floor,
                                      const std::map<int, std::string>& types = {});

// Draws text in a 5x7 pixel font (upper-case letters, digits, space and
// . - ( ) / % and a lower-case m for metres; other lower-case letters are
// drawn as upper case, other characters as spaces), each font pixel `scale` image pixels, with its top-left corner at
// (x, y), in `color`, over a one-pixel halo of `halo`. Clipped at the image's
// edges. Returns the text's width in image pixels.
int DrawText(Image8& image, int x, int y, const std::string& text, int scale, Rgb8 color, Rgb8 halo);
int TextWidth(const std::string& text, int scale);

}  // namespace openplace
