#pragma once
#include "openplace/geometry/polygon.h"
#include "openplace/segment/grid.h"

#include <vector>

namespace openplace {

// The outer boundary of the largest 4-connected part of region `id`, traced
// along cell edges, in world coordinates, counter-clockwise, then simplified
// (Douglas-Peucker with `tolerance_m`; the unsimplified outline is kept when
// simplification would make it non-simple). Empty when the region is empty.
Polygon2 TraceRegion(const LabelGrid& labels, int32_t id, double tolerance_m);

// TraceRegion for every id in 1..max_id (element id - 1), in one pass over the
// grid to find each region's box and then one pass over each box: the cost is
// the grid plus the regions' boxes, not the grid times the number of regions.
std::vector<Polygon2> TraceRegions(const LabelGrid& labels, int32_t max_id, double tolerance_m);

// Douglas-Peucker on a closed polygon.
Polygon2 SimplifyPolygon(const Polygon2& polygon, double tolerance);

// Cells whose centres lie inside the polygon get `value` (even-odd scanline fill).
void RasterizePolygon(const Polygon2& polygon, int32_t value, LabelGrid& grid);

}  // namespace openplace
