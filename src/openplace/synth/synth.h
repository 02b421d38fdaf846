#pragma once
// `openplace synth`: a whole synthetic building, from a procedural plan or a
// given layout, to a labelled scan and its ground truth.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "openplace/io/layout.h"
#include "openplace/io/point_cloud.h"
#include "openplace/synth/floorplan.h"
#include "openplace/synth/furnish.h"
#include "openplace/synth/sampling.h"
#include "openplace/synth/scene.h"

namespace openplace::synth {

struct SynthOptions {
  uint64_t seed = 1;
  FloorPlanOptions plan;  // used when no layout is given
  SamplingOptions sampling;
  bool ceiling = true;
  // Wall thicknesses; negative: drawn from the seed (interior 0.1-0.18 m,
  // exterior 0.2-0.3 m).
  double interior_wall_thickness_m = -1;
  double exterior_wall_thickness_m = -1;
  // Harder buildings; the defaults leave the building as it was.
  // Floors above the ground floor keep only the rooms whose centroid lies in
  // this share of the building's length (the far end is removed): a smaller
  // upper footprint over the ground floor's roof.
  double upper_floor_share = 1.0;
  // A straight flight of solid steps (0.18 m rise, 0.28 m going, 1 m wide)
  // along the ground floor's corridor (else its largest room), rising
  // towards the ceiling: horizontal surfaces at every height of a storey.
  bool stairs = false;
  // Open-plan kitchens get a 0.9 m high counter along the open side, the only
  // thing between them and the dining room.
  bool kitchen_counter = false;
  // The building's four outer corners cut off at 45 degrees, this many
  // metres along each side: diagonal exterior walls. 0: none.
  double corner_chamfer_m = 0.0;
  // The building's four outer corners rounded into quarter circles of this
  // radius in metres (16 straight pieces each): curved exterior walls. 0:
  // none; not with corner_chamfer_m.
  double corner_arc_m = 0.0;
  // Cavity walls: every wall at least this plus 0.1 m thick is built as two
  // leaves with a hollow of this width between them, not closed at the door
  // and window reveals (a scanner sees into the hollow there, and reads floor
  // and ceiling inside it). 0: solid walls.
  double wall_cavity_m = 0.0;
  // The ground floor's living room (else its largest room beside the
  // corridor) rises through the storey above, which has a void over it
  // (synth/double_height.h). Procedural plans of two or more floors only.
  bool double_height_room = false;
  void Check() const;
};

struct SynthResult {
  BuildingLayout truth;  // floors, rooms, doors, windows, objects
  PointCloud cloud;      // with colours, labels, instances and class names
  SceneOptions scene_options;
};

// A procedural building (layout == nullptr) or one built from `layout`
// (floors filled in when missing, doors added where rooms are unreachable,
// furniture placed by room type when it has no objects).
SynthResult Synthesize(const SynthOptions& options, const BuildingLayout* layout = nullptr);

// Writes DIR/scan.ply, DIR/scan.labels.json and DIR/truth.json (each
// atomically); creates DIR.
void WriteSynthOutput(const std::filesystem::path& dir, const SynthResult& result);

}  // namespace openplace::synth
