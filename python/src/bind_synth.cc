// synth: synthetic buildings with ground truth (a labelled scan and truth.json).
#include "common.h"
#include "openplace/io/layout.h"
#include "openplace/synth/synth.h"
#include "openplace/util/error.h"

namespace openplace::python {

void BindSynth(py::module_& m) {
  using namespace synth;
  OptionsBinder<FloorPlanOptions>(m, "FloorPlanOptions", "The procedural floor plan (synth).")
      .field("floors", &FloorPlanOptions::floors, "1 to 4")
      .field("rooms_per_floor", &FloorPlanOptions::rooms_per_floor, "4 to 30 (a corridor counts as a room)")
      .field("min_wall_height_m", &FloorPlanOptions::min_wall_height_m, "storey wall height drawn in this range")
      .field("max_wall_height_m", &FloorPlanOptions::max_wall_height_m, "")
      .field("slab_thickness_m", &FloorPlanOptions::slab_thickness_m, "between one floor's ceiling and the next floor")
      .field("open_plan_probability", &FloorPlanOptions::open_plan_probability,
             "kitchen and dining room without a wall")
      .field("l_shape_probability", &FloorPlanOptions::l_shape_probability,
             "a back room cut out of a big room's corner")
      .field("door_min_width_m", &FloorPlanOptions::door_min_width_m, "")
      .field("door_max_width_m", &FloorPlanOptions::door_max_width_m, "")
      .field("door_height_m", &FloorPlanOptions::door_height_m, "")
      .done();
  OptionsBinder<SamplingOptions>(m, "SamplingOptions", "How the scan is sampled from the scene (synth).")
      .property(
          "mode", [](const SamplingOptions& o) { return o.mode == SamplingMode::kUniform ? "uniform" : "scanner"; },
          [](SamplingOptions& o, const std::string& v) {
            Require(v == "scanner" || v == "uniform", "sampling mode must be 'scanner' or 'uniform', not '" + v + "'");
            o.mode = v == "uniform" ? SamplingMode::kUniform : SamplingMode::kScanner;
          },
          "'scanner' (stations casting rays) or 'uniform' (every surface)")
      .field("density_per_m2", &SamplingOptions::density_per_m2, "points per m^2 of surface when target_points is 0")
      .field("target_points", &SamplingOptions::target_points, "> 0: exactly this many points")
      .field("noise_m", &SamplingOptions::noise_m, "Gaussian noise per axis")
      .field("outlier_fraction", &SamplingOptions::outlier_fraction, "")
      .field("station_area_m2", &SamplingOptions::station_area_m2, "one scanner station per this much room area")
      .field("max_stations_per_room", &SamplingOptions::max_stations_per_room, "")
      .field("scanner_min_height_m", &SamplingOptions::scanner_min_height_m, "")
      .field("scanner_max_height_m", &SamplingOptions::scanner_max_height_m, "")
      .field("max_range_m", &SamplingOptions::max_range_m, "")
      .field("threads", &SamplingOptions::threads, "0: all cores")
      .done();
  OptionsBinder<SynthOptions>(m, "SynthOptions", "A synthetic building (openplace synth).")
      .field("seed", &SynthOptions::seed, "")
      .field("plan", &SynthOptions::plan, "FloorPlanOptions (used without a layout)")
      .field("sampling", &SynthOptions::sampling, "SamplingOptions")
      .field("ceiling", &SynthOptions::ceiling, "")
      .field("interior_wall_thickness_m", &SynthOptions::interior_wall_thickness_m, "negative: drawn from the seed")
      .field("exterior_wall_thickness_m", &SynthOptions::exterior_wall_thickness_m, "negative: drawn from the seed")
      .field("upper_floor_share", &SynthOptions::upper_floor_share, "upper floors keep this share of the length")
      .field("stairs", &SynthOptions::stairs, "a flight of steps along the ground floor's corridor")
      .field("kitchen_counter", &SynthOptions::kitchen_counter, "a counter between open-plan kitchen and dining room")
      .field("corner_chamfer_m", &SynthOptions::corner_chamfer_m, "outer corners cut at 45 degrees")
      .field("corner_arc_m", &SynthOptions::corner_arc_m, "outer corners rounded into quarter circles of this radius")
      .field("double_height_room", &SynthOptions::double_height_room,
             "a ground-floor room rising through the storey above")
      .field("wall_cavity_m", &SynthOptions::wall_cavity_m, "walls this plus 0.1 m thick get a hollow this wide")
      .done();

  m.def(
      "_synth",
      [](const SynthOptions& options, const std::optional<std::filesystem::path>& layout_path, py::object progress) {
        PythonProgress reporter(std::move(progress));
        SynthOptions o = options;
        o.sampling.progress = reporter.Callback();
        SynthResult result;
        try {
          result = WithoutGil([&] {
            o.Check();
            std::optional<BuildingLayout> layout;
            if (layout_path) layout = ReadLayout(*layout_path);
            return Synthesize(o, layout ? &*layout : nullptr);
          });
        } catch (...) {
          reporter.Rethrow();
          throw;
        }
        auto cloud = std::make_shared<PointCloud>(std::move(result.cloud));
        return py::make_tuple(cloud, JsonToPython(LayoutToJson(result.truth)));
      },
      py::arg("options"), py::arg("layout") = py::none(), py::arg("progress") = py::none());
}

}  // namespace openplace::python
