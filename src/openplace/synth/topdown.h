#pragma once
// Top-down pictures of a labelled cloud, one per floor, for people to look
// at: each cell shows the class of its highest point below the ceiling,
// with the ground-truth room outlines drawn over it.
#include "openplace/io/layout.h"
#include "openplace/io/png.h"
#include "openplace/io/point_cloud.h"

namespace openplace::synth {

// A stable, distinct colour per class id (walls black, floor light grey).
Rgb8 ClassColor(int32_t label);

Image8 RenderTopDown(const PointCloud& cloud, const BuildingLayout& truth, int floor_index, double cell_m = 0.05);

}  // namespace openplace::synth
