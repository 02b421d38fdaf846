// segment: floors, the maps of Eq. (1)-(3) and room polygons, from a cloud,
// a scan file or a 2D map.
#include "common.h"
#include "openplace/cli/commands.h"
#include "openplace/cli/shipped_data.h"
#include "openplace/geometry/polygon.h"
#include "openplace/io/occupancy_map.h"
#include "openplace/segment/segment.h"
#include "openplace/util/error.h"

namespace openplace::python {

namespace {

void BindSegmentOptions(py::module_& m) {
  OptionsBinder<MapOptions>(m, "MapOptions", "The density, border and combined maps (Eq. 1-3).")
      .field("cell_m", &MapOptions::cell_m, "grid cell size")
      .field("margin_m", &MapOptions::margin_m, "grid border around the floor's points")
      .field("max_cells_per_side", &MapOptions::max_cells_per_side, "a larger grid is an error")
      .field("band_clearance_m", &MapOptions::band_clearance_m, "skipped above the floor and below the ceiling")
      .field("density_percentile", &MapOptions::density_percentile, "G_den = min(1, count / this percentile)")
      .field("slices", &MapOptions::slices, "N horizontal slices between floor and ceiling")
      .field("delta_b", &MapOptions::delta_b, "keep slices with S / delta_b < S_k ...")
      .field("delta_t", &MapOptions::delta_t, "... < S / delta_t")
      .field("border_vote", &MapOptions::border_vote, "a border cell is occupied in this share of kept slices")
      .field("occupancy_points_per_m2", &MapOptions::occupancy_points_per_m2, "thinning for occupancy; 0: every point")
      .field("slice_dilation_cells", &MapOptions::slice_dilation_cells, "")
      .field("gamma", &MapOptions::gamma, "Eq. 3: G_combine = gamma * G_den + (1 - gamma) * G_border")
      .field("door_top_m", &MapOptions::door_top_m, "lintel map: occupied above this height ...")
      .field("body_low_m", &MapOptions::body_low_m, "... and free between body_low_m ...")
      .field("body_high_m", &MapOptions::body_high_m, "... and body_high_m")
      .field("ceiling_band_m", &MapOptions::ceiling_band_m, "near_ceiling map band")
      .field("footprint_max_hole_m2", &MapOptions::footprint_max_hole_m2, "footprint gaps filled up to this area")
      .done();
  OptionsBinder<FloorSplitOptions>(m, "FloorSplitOptions", "Splitting a scan into floors.")
      .field("bin_m", &FloorSplitOptions::bin_m, "height histogram bin")
      .field("area_cell_m", &FloorSplitOptions::area_cell_m, "")
      .field("min_storey_m", &FloorSplitOptions::min_storey_m, "")
      .field("max_storey_m", &FloorSplitOptions::max_storey_m, "")
      .field("max_slab_m", &FloorSplitOptions::max_slab_m, "")
      .field("peak_fraction", &FloorSplitOptions::peak_fraction, "")
      .field("level", &FloorSplitOptions::level, "correct a tilt of a few degrees first")
      .field("max_tilt_deg", &FloorSplitOptions::max_tilt_deg, "")
      .field("seed", &FloorSplitOptions::seed, "")
      .done();
  using G = GeometricDetectorOptions;
  OptionsBinder<G>(m, "GeometricDetectorOptions", "The geometric room detector on the combined map.")
      .field("use_border", &G::use_border, "border cells (Eq. 2) are walls")
      .field("use_density", &G::use_density, "dense cells of G_den are walls")
      .field("wall_density", &G::wall_density, "")
      .field("wall_reaches_ceiling", &G::wall_reaches_ceiling, "")
      .field("partial_wall_vote", &G::partial_wall_vote, "")
      .field("lintels_close_doors", &G::lintels_close_doors, "")
      .field("wall_closing_m", &G::wall_closing_m, "")
      .field("clutter_max_area_m2", &G::clutter_max_area_m2, "")
      .field("clutter_min_half_width_m", &G::clutter_min_half_width_m, "")
      .field("clutter_max_elongation", &G::clutter_max_elongation, "")
      .field("door_max_width_m", &G::door_max_width_m, "")
      .field("door_contrast_m", &G::door_contrast_m, "")
      .field("door_needs_lintel", &G::door_needs_lintel, "")
      .field("lintel_min_cells", &G::lintel_min_cells, "")
      .field("wall_gap_max_m", &G::wall_gap_max_m, "")
      .field("wall_gap_min_stub_m", &G::wall_gap_min_stub_m, "")
      .field("wall_gap_max_thickness_m", &G::wall_gap_max_thickness_m, "")
      .field("wall_gap_min_side_m", &G::wall_gap_min_side_m, "")
      .field("wall_gap_open_m", &G::wall_gap_open_m, "")
      .field("min_room_area_m2", &G::min_room_area_m2, "")
      .field("min_floor_seen_share", &G::min_floor_seen_share, "")
      .field("grow_into_walls", &G::grow_into_walls, "")
      .field("wall_growth_m", &G::wall_growth_m, "")
      .done();
  OptionsBinder<SensorFrameOptions>(m, "SensorFrameOptions", "The input's up axis and unit.")
      .field("up", &SensorFrameOptions::up, "auto, z, y, x, -z, -y or -x")
      .field("units", &SensorFrameOptions::units, "auto, m, cm or mm")
      .field("sample_points", &SensorFrameOptions::sample_points, "")
      .field("axis_advantage", &SensorFrameOptions::axis_advantage, "")
      .done();
  using L = LearnedDetectorOptions;
  OptionsBinder<L>(m, "LearnedDetectorOptions", "The learned and fused room detectors (the region network).")
      .field("seed_interior", &L::seed_interior, "learned: watershed seeds have P(interior) at least this ...")
      .field("seed_min_area_m2", &L::seed_min_area_m2, "... in components of at least this area")
      .field("room_max_outside", &L::room_max_outside, "learned: room cells have P(outside) below this")
      .field("min_region_area_m2", &L::min_region_area_m2, "learned: smaller regions are dropped")
      .field("fused_boundary", &L::fused_boundary, "fused: P(boundary) + P(door) at least this become walls")
      .field("fused_extent", &L::fused_extent, "fused: rooms grow into the cells with P(outside) low")
      .done();
  OptionsBinder<OpenPlanOptions>(m, "OpenPlanOptions",
                                 "Open-plan regions of labelled clouds split by what they hold (docs/SEGMENTATION.md, 3c).")
      .field("enabled", &OpenPlanOptions::enabled, "False: regions stay whole (`--no-open-plan-split`)")
      .field("types", &OpenPlanOptions::types, "types that share open-plan spaces; each side gets one")
      .field("min_gain_nats", &OpenPlanOptions::min_gain_nats, "log-likelihood gain a split must bring")
      .field("smoothing", &OpenPlanOptions::smoothing, "")
      .field("min_part_area_m2", &OpenPlanOptions::min_part_area_m2, "")
      .field("min_part_width_m", &OpenPlanOptions::min_part_width_m, "")
      .field("min_height_m", &OpenPlanOptions::min_height_m, "")
      .field("max_height_m", &OpenPlanOptions::max_height_m, "")
      .field("min_object_points", &OpenPlanOptions::min_object_points, "")
      .field("object_cell_m", &OpenPlanOptions::object_cell_m, "")
      .done();
  OptionsBinder<SegmentOptions>(m, "SegmentOptions", "openplace segment.")
      .field("maps", &SegmentOptions::maps, "MapOptions")
      .field("floors", &SegmentOptions::floors, "FloorSplitOptions")
      .field("detector", &SegmentOptions::detector, "GeometricDetectorOptions")
      .property(
          "detector_kind", [](const SegmentOptions& o) { return std::string(DetectorKindName(o.detector_kind)); },
          [](SegmentOptions& o, const std::string& kind) { o.detector_kind = ParseDetectorKind(kind); },
          "geometric, learned or fused (`openplace segment --detector`)")
      .field("region_model", &SegmentOptions::region_model,
             "learned/fused: the network; empty: the shipped one (segment() fills it in)")
      .field("learned", &SegmentOptions::learned, "LearnedDetectorOptions")
      .field("open_plan", &SegmentOptions::open_plan, "OpenPlanOptions (room contents: the furniture catalogue's)")
      .field("polygon_tolerance_m", &SegmentOptions::polygon_tolerance_m, "Douglas-Peucker tolerance of outlines")
      .field("map_door_contrast_m", &SegmentOptions::map_door_contrast_m, "2D maps: door_contrast_m")
      .field("map_wall_gap_m", &SegmentOptions::map_wall_gap_m, "2D maps: wall_gap_max_m")
      .field("threads", &SegmentOptions::threads, "floors segmented at once (0: one per core)")
      .done();
}

// A room as a dict; the polygon in the input's coordinates (+ offset), (N, 2).
py::dict RoomDict(const RoomInfo& room, const Eigen::Vector3d& offset) {
  py::array_t<double> polygon({room.polygon.size(), size_t(2)});
  auto p = polygon.mutable_unchecked<2>();
  for (size_t i = 0; i < room.polygon.size(); ++i) {
    p(i, 0) = room.polygon[i].x() + offset.x();
    p(i, 1) = room.polygon[i].y() + offset.y();
  }
  py::dict d;
  d["id"] = room.id;
  d["floor"] = room.floor;
  d["type"] = room.type;
  d["polygon"] = polygon;
  d["area_m2"] = Area(room.polygon);
  d["score"] = room.score ? py::cast(*room.score) : py::none();
  return d;
}

template <typename T>
py::object GridOrNone(const Grid<T>& grid, py::handle owner) {
  if (grid.data.empty()) return py::none();
  return GridView(grid.data, grid.width(), grid.height(), owner);
}

// The result class: rooms, floors with their maps as views, notes, saving.
void BindSegmentation(py::module_& m) {
  py::class_<Segmentation, std::shared_ptr<Segmentation>>(m, "Segmentation", "Floors and rooms of a scan or 2D map.")
      .def_property_readonly(
          "rooms",
          [](const Segmentation& s) {
            py::list rooms;
            for (const RoomInfo& r : s.layout.rooms) rooms.append(RoomDict(r, s.offset_m));
            return rooms;
          },
          "list of dicts: id, floor, type, polygon ((N, 2) metres, counter-clockwise), area_m2, score")
      .def_property_readonly(
          "floors",
          [](py::object self) {
            const auto& s = self.cast<const Segmentation&>();
            py::list floors;
            for (size_t k = 0; k < s.floors.size(); ++k) {
              const FloorSegmentation& f = s.floors[k];
              const FloorMaps& maps = f.maps;
              py::dict d;
              d["index"] = maps.floor_index;
              if (const FloorInfo* info = s.layout.FindFloor(maps.floor_index)) {
                d["z_floor"] = info->z_floor + s.offset_m.z();
                d["z_ceiling"] = info->z_ceiling + s.offset_m.z();
              }
              d["cell_m"] = maps.spec.cell_m;
              d["origin"] = py::make_tuple(maps.spec.origin_x + s.offset_m.x(), maps.spec.origin_y + s.offset_m.y());
              d["density"] = GridOrNone(maps.density, self);
              d["border"] = GridOrNone(maps.border, self);
              d["combined"] = GridOrNone(maps.combined, self);
              d["footprint"] = GridOrNone(maps.footprint, self);
              d["labels"] = GridOrNone(f.rooms, self);
              d["free"] = GridOrNone(f.free_space, self);
              floors.append(d);
            }
            return floors;
          },
          "list of dicts per floor: index, z_floor, z_ceiling, cell_m, origin (x, y of cell (0, 0)'s corner), and the "
          "maps as (height, width) views, row 0 = lowest y: density, border, combined, footprint, labels (room ids), "
          "free")
      .def_readonly("notes", &Segmentation::notes)
      .def_readonly("warnings", &Segmentation::warnings)
      .def_readonly("from_2d_map", &Segmentation::from_2d_map)
      .def_property_readonly(
          "offset",
          [](const Segmentation& s) { return py::make_tuple(s.offset_m.x(), s.offset_m.y(), s.offset_m.z()); })
      .def(
          "to_json",
          [](const Segmentation& s) {
            BuildingLayout layout = s.layout;
            TranslateLayout(layout, s.offset_m);
            return JsonToPython(LayoutToJson(layout));
          },
          "The layout as rooms.json holds it (docs/FORMATS.md).")
      .def(
          "save",
          [](const Segmentation& s, const std::filesystem::path& dir) {
            WithoutGil([&] {
              WriteSegmentation(dir, s);
              return 0;
            });
          },
          py::arg("dir"), "rooms.json and the pictures, as `openplace segment --out DIR` writes them.")
      .def("__repr__", [](const Segmentation& s) {
        return "<openplace.Segmentation " + std::to_string(s.layout.floors.size()) + " floors, " +
               std::to_string(s.layout.rooms.size()) + " rooms>";
      });
}

}  // namespace

void BindSegment(py::module_& m) {
  BindSegmentOptions(m);
  BindSegmentation(m);
  m.def(
      "_segment",
      [](py::object input, const SegmentOptions& options, const SensorFrameOptions& frame,
         std::optional<double> resolution_m, py::object progress) {
        PythonProgress reporter(std::move(progress));
        SegmentOptions o = options;
        cli::UseShippedRegionNet(o);
        cli::UseCatalogueRoomContents(o);
        o.progress = reporter.Callback();
        std::shared_ptr<const PointCloud> given;
        std::filesystem::path path;
        if (py::isinstance<PointCloud>(input)) {
          given = input.cast<std::shared_ptr<PointCloud>>();
        } else {
          path = input.cast<std::filesystem::path>();
        }
        try {
          return std::make_shared<Segmentation>(WithoutGil([&] {
            o.Check();
            frame.Check();
            if (given) {
              PointCloud cloud = *given;
              o.input_frame = DetectSensorFrame(cloud, frame);
              cli::LogSensorFrame("the given cloud", cloud, o.input_frame);
              ApplySensorFrame(cloud, o.input_frame);
              return SegmentPointCloud(cloud, o);
            }
            if (cli::IsMapInput(path)) return SegmentOccupancyMap(ReadOccupancyMap(path, resolution_m), o);
            const PointCloud cloud = cli::ReadCloudInWorldFrame(path, frame, o.input_frame);
            return SegmentPointCloud(cloud, o);
          }));
        } catch (...) {
          reporter.Rethrow();
          throw;
        }
      },
      py::arg("input"), py::arg("options"), py::arg("frame"), py::arg("resolution_m") = py::none(),
      py::arg("progress") = py::none());
}

}  // namespace openplace::python
