// detect (+ select's queries): building maps, built from a cloud, a scan file
// or a 2D map, saved and loaded as map directories, and asked instructions
// exactly as `openplace query --json` answers them.
#include <mutex>

#include "common.h"
#include "openplace/cli/commands.h"
#include "openplace/geometry/polygon.h"
#include "openplace/select/query_json.h"
#include "openplace/util/error.h"

namespace openplace::python {

namespace {

void BindBuildOptions(py::module_& m) {
  OptionsBinder<CameraPlacementOptions>(m, "CameraPlacementOptions", "Snap's cameras (Eq. 4).")
      .field("views", &CameraPlacementOptions::views, "M cameras per room on the inscribed ellipse")
      .field("fov_deg", &CameraPlacementOptions::fov_deg, "horizontal field of view")
      .field("width", &CameraPlacementOptions::width, "image width, px")
      .field("height", &CameraPlacementOptions::height, "image height, px")
      .field("clearance_m", &CameraPlacementOptions::clearance_m, "")
      .field("shrink_step", &CameraPlacementOptions::shrink_step, "")
      .done();
  OptionsBinder<RenderOptions>(m, "RenderOptions", "Snap's point-splatting renderer.")
      .field("point_spacing_m", &RenderOptions::point_spacing_m, "0: estimated from the points")
      .field("splat_scale", &RenderOptions::splat_scale, "")
      .field("max_splat_px", &RenderOptions::max_splat_px, "")
      .field("near_m", &RenderOptions::near_m, "")
      .done();
  OptionsBinder<SnapOptions>(m, "SnapOptions", "The Snap stage.")
      .field("cameras", &SnapOptions::cameras, "CameraPlacementOptions")
      .field("render", &SnapOptions::render, "RenderOptions")
      .field("room_margin_m", &SnapOptions::room_margin_m, "")
      .field("z_margin_m", &SnapOptions::z_margin_m, "")
      .field("remove_outliers", &SnapOptions::remove_outliers, "")
      .field("threads", &SnapOptions::threads, "0: all cores")
      .done();
  OptionsBinder<KMeansOptions>(m, "KMeansOptions", "K representative views per room.")
      .field("k", &KMeansOptions::k, "")
      .field("max_iterations", &KMeansOptions::max_iterations, "")
      .field("seed", &KMeansOptions::seed, "")
      .done();
  OptionsBinder<BuildOptions>(m, "BuildOptions", "openplace build.")
      .field("segment", &BuildOptions::segment, "SegmentOptions (when no rooms are given)")
      .field("snap", &BuildOptions::snap, "SnapOptions")
      .field("kmeans", &BuildOptions::kmeans, "KMeansOptions")
      .property(
          "aggregation", [](const BuildOptions& o) { return AggregationName(o.aggregation); },
          [](BuildOptions& o, const std::string& v) { o.aggregation = ParseAggregation(v); },
          "room-to-text similarity over the representatives: 'max' or 'mean'")
      .field("center_types", &BuildOptions::center_types, "")
      .field("center_rooms", &BuildOptions::center_rooms, "")
      .field("goal_clearance_m", &BuildOptions::goal_clearance_m, "")
      .field("write_snapshots", &BuildOptions::write_snapshots, "keep the views as PNGs (maps built into a directory)")
      .done();
}

// A map and what its queries need, made on the first query: the encoder it
// was built with and its calibration (the shipped one for how it was built,
// or a given file), whose fusion re-types the rooms.
class Map {
 public:
  Map(BuildingMap map, std::filesystem::path dir) : map_(std::move(map)), dir_(std::move(dir)) {}

  void Configure(std::optional<std::filesystem::path> calibration, std::string model, std::filesystem::path wordnet) {
    calibration_given_ = std::move(calibration);
    model_ = std::move(model);
    wordnet_ = std::move(wordnet);
  }

  py::list Rooms() {
    WithoutGil([&] {
      PrepareCalibration();
      return 0;
    });
    py::list rooms;
    for (size_t i = 0; i < map_.layout.rooms.size(); ++i) {
      const RoomInfo& r = map_.layout.rooms[i];
      const MapRoom& mr = map_.rooms[i];
      py::array_t<double> polygon({r.polygon.size(), size_t(2)});
      auto p = polygon.mutable_unchecked<2>();
      for (size_t k = 0; k < r.polygon.size(); ++k) {
        p(k, 0) = r.polygon[k].x();
        p(k, 1) = r.polygon[k].y();
      }
      py::dict types;
      for (size_t t = 0; t < map_.posterior_types.size() && t < mr.type_probabilities.size(); ++t) {
        types[py::str(map_.posterior_types[t])] = mr.type_probabilities[t];
      }
      py::list evidence;
      if (mr.has_shape()) evidence.append("shape");
      if (mr.embedding.informative_views > 0) evidence.append("views");
      py::dict d;
      d["id"] = r.id;
      d["floor"] = r.floor;
      d["type"] = r.type;
      d["polygon"] = polygon;
      d["area_m2"] = Area(r.polygon);
      d["type_probabilities"] = types;
      d["evidence"] = evidence;
      d["goal"] = py::make_tuple(mr.goal.x(), mr.goal.y());
      d["goal_clearance_m"] = mr.goal_clearance_m;
      rooms.append(d);
    }
    return rooms;
  }

  py::object Query(const std::string& instruction, const std::string& method, py::object alpha,
                   const std::string& coverage, const std::string& sets, uint64_t seed, py::object confidence) {
    QueryOptions options;
    if (!confidence.is_none()) options.confidence = confidence.cast<double>();
    options.method = ParseConformalMethod(method);
    options.coverage = ParseCoverage(coverage);
    if (!sets.empty()) options.sets = ParseSetKind(sets);
    options.seed = seed;
    if (py::isinstance<py::str>(alpha)) {
      Require(alpha.cast<std::string>() == "best", "query: alpha wants a number in (0, 1), 'best' or None");
      options.alpha_best = true;
    } else if (!alpha.is_none()) {
      options.alpha = alpha.cast<double>();
    }
    const nlohmann::ordered_json result = WithoutGil([&] {
      Require(instruction.find_first_not_of(" \t\r\n") != std::string::npos, "query: the instruction is empty");
      options.Check();
      PrepareCalibration();
      const Encoder& encoder = PrepareEncoder();
      if (!calibration_ && options.method != ConformalMethod::kTop1) throw Error(calibration_error_);
      const QueryResult r =
          openplace::Query(map_, encoder, calibration_ ? &*calibration_ : nullptr, instruction, options);
      return QueryResultJson(r, calibration_path_);
    });
    return JsonToPython(result);
  }

  void Save(const std::filesystem::path& dir) {
    WithoutGil([&] {
      std::filesystem::create_directories(dir);
      WriteMapFiles(dir, map_);
      return 0;
    });
    dir_ = dir;
  }

  const BuildingMap& map() const { return map_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  // The calibration (once; rooms re-typed with its fusion), else why there is none.
  void PrepareCalibration() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (calibration_tried_) return;
    calibration_tried_ = true;
    try {
      calibration_ = cli::CalibrationForMap(map_, calibration_given_, &calibration_path_);
      ApplyFusion(map_, calibration_->scoring.fusion);
    } catch (const FileError&) {
      calibration_tried_ = false;
      throw;  // a damaged or mismatched calibration file is an error, not a missing one
    } catch (const Error& e) {
      if (calibration_given_) {
        calibration_tried_ = false;
        throw;
      }
      calibration_error_ = e.what();
    }
  }
  const Encoder& PrepareEncoder() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!encoder_) encoder_ = cli::EncoderForMap(map_, wordnet_, model_);
    return *encoder_;
  }

  BuildingMap map_;
  std::filesystem::path dir_;
  std::optional<std::filesystem::path> calibration_given_;
  std::string model_;
  std::filesystem::path wordnet_;
  std::mutex mutex_;
  bool calibration_tried_ = false;
  std::optional<Calibration> calibration_;
  std::string calibration_path_, calibration_error_;
  std::unique_ptr<Encoder> encoder_;
};

}  // namespace

void BindDetect(py::module_& m) {
  BindBuildOptions(m);
  py::class_<Map, std::shared_ptr<Map>>(m, "_Map")
      .def_static(
          "load",
          [](const std::filesystem::path& dir, std::optional<std::filesystem::path> calibration,
             const std::string& model, const std::filesystem::path& wordnet) {
            auto map = std::make_shared<Map>(WithoutGil([&] { return ReadMap(dir); }), dir);
            map->Configure(std::move(calibration), model, wordnet);
            return map;
          },
          py::arg("dir"), py::arg("calibration") = py::none(), py::arg("model") = "", py::arg("wordnet") = "")
      .def_static(
          "build",
          [](py::object input, const BuildOptions& build, const std::string& encoder, const std::string& model,
             const std::filesystem::path& wordnet, const std::filesystem::path& out,
             std::optional<std::filesystem::path> rooms, std::optional<std::filesystem::path> shape_prior,
             bool no_shape_prior, bool ignore_labels, const SensorFrameOptions& frame,
             std::optional<double> resolution_m, py::object progress) {
            cli::BuildCommandOptions o;
            o.build = build;
            o.encoder.name = encoder;
            o.encoder.model = model;
            o.encoder.wordnet_dir = wordnet;
            o.encoder.cache_dir = cli::EncoderCacheDir();
            o.out = out;
            o.rooms = rooms;
            o.shape_prior = shape_prior;
            o.no_shape_prior = no_shape_prior;
            o.ignore_labels = ignore_labels;
            o.frame = frame;
            o.resolution_m = resolution_m;
            std::optional<PointCloud> cloud;
            if (py::isinstance<PointCloud>(input)) {
              cloud = input.cast<const PointCloud&>();  // converted to metres, z up, on this copy
            } else {
              o.input = input.cast<std::filesystem::path>();
            }
            PythonProgress reporter(std::move(progress));
            try {
              auto map = std::make_shared<Map>(WithoutGil([&] {
                                                 o.build.Check();
                                                 frame.Check();
                                                 BuildingMap built =
                                                     cli::BuildFromInput(o, std::move(cloud), reporter.Callback());
                                                 // What the directory holds (stored numbers are rounded), so that
                                                 // queries answer as `openplace query` on it does.
                                                 return out.empty() ? built : ReadMap(out);
                                               }),
                                               out);
              map->Configure(std::nullopt, model, wordnet);
              return map;
            } catch (...) {
              reporter.Rethrow();
              throw;
            }
          },
          py::arg("input"), py::arg("options"), py::arg("encoder"), py::arg("model"), py::arg("wordnet"),
          py::arg("out"), py::arg("rooms"), py::arg("shape_prior"), py::arg("no_shape_prior"), py::arg("ignore_labels"),
          py::arg("frame"), py::arg("resolution_m"), py::arg("progress"))
      .def("configure", &Map::Configure, py::arg("calibration"), py::arg("model"), py::arg("wordnet"))
      .def("rooms", &Map::Rooms)
      .def("query", &Map::Query, py::arg("instruction"), py::arg("method"), py::arg("alpha"), py::arg("coverage"),
           py::arg("sets"), py::arg("seed"), py::arg("confidence"))
      .def("save", &Map::Save, py::arg("dir"))
      .def_property_readonly("dir", [](const Map& m) { return m.dir().string(); })
      .def_property_readonly("typing", [](const Map& m) { return m.map().Typing(); })
      .def_property_readonly("encoder", [](const Map& m) { return m.map().encoder.identity; })
      .def_property_readonly("source", [](const Map& m) { return m.map().source; })
      .def_property_readonly("notes", [](const Map& m) { return m.map().notes; })
      .def_property_readonly("floors", [](const Map& m) {
        py::list floors;
        for (const FloorInfo& f : m.map().layout.floors) {
          py::dict d;
          d["index"] = f.index;
          d["z_floor"] = f.z_floor;
          d["z_ceiling"] = f.z_ceiling;
          floors.append(d);
        }
        return floors;
      });
}

}  // namespace openplace::python
