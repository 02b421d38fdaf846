#pragma once
// Each subcommand: a Register function that adds its flags to the CLI11 app
// and a Run function with plain options that tests can call directly.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "openplace/cli/terminal.h"
#include "openplace/detect/map.h"
#include "openplace/encode/encoder.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/eval/segment_metrics.h"
#include "openplace/hub/model_hub.h"
#include "openplace/segment/segment.h"
#include "openplace/select/calibration_file.h"
#include "openplace/select/query.h"
#include "openplace/serve/export.h"
#include "openplace/serve/server.h"
#include "openplace/synth/synth.h"

namespace openplace::cli {

using Runner = std::function<int()>;

struct SynthCommandOptions {
  std::filesystem::path out;
  std::optional<std::filesystem::path> layout;
  synth::SynthOptions synth;
  bool preview = false;  // write floor<K>_topdown.png
};
int RunSynth(const SynthCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterSynth(CLI::App& app, const GlobalFlags& flags);

struct InfoCommandOptions {
  std::filesystem::path input;
  bool json = false;
};
int RunInfo(const InfoCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterInfo(CLI::App& app, const GlobalFlags& flags);

struct FeaturesCommandOptions {
  std::vector<std::filesystem::path> layouts;
  std::filesystem::path out;  // empty: stdout
  bool neighbours = false;    // add the neighbour_ids column (the shape prior's context stage)
};
int RunFeatures(const FeaturesCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterFeatures(CLI::App& app, const GlobalFlags& flags);

struct DemoCommandOptions {
  std::filesystem::path out = "openplace-demo";
  uint64_t seed = 7;
};
int RunDemo(const DemoCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterDemo(CLI::App& app, const GlobalFlags& flags);

// .yaml, .yml, .png or .pgm: a 2D occupancy map rather than a point cloud.
bool IsMapInput(const std::filesystem::path& path);
// Reads a point cloud and converts it to metres with z up (DetectSensorFrame
// with `frame_options`), saying in one line what it found; `frame` receives it.
PointCloud ReadCloudInWorldFrame(const std::filesystem::path& path, const SensorFrameOptions& frame_options,
                                 SensorFrame& frame);
// The line that says what DetectSensorFrame found for `name` (a warning when
// it guessed a conversion), and the re-centring offset when there is one.
void LogSensorFrame(const std::string& name, const PointCloud& cloud, const SensorFrame& frame);
// --up and --units on a command.
void AddSensorFrameOptions(CLI::App& app, SensorFrameOptions& options);
// --detector, --region-model, --fused-boundary (segment and build).
void AddDetectorOptions(CLI::App& app, SegmentOptions& options);

struct SegmentCommandOptions {
  std::filesystem::path input;
  std::filesystem::path out;
  std::optional<double> resolution_m;                  // for PNG/PGM maps without YAML
  std::optional<double> free_thresh, occupied_thresh;  // override the map's (or ROS's default) thresholds
  bool negate = false;
  SensorFrameOptions frame;
  SegmentOptions segment;
  // Point clouds: keep these rooms (rooms.json or truth.json, in the scan's
  // frame) and only find their doors (FindDoorsOfRooms).
  std::optional<std::filesystem::path> rooms;
};
int RunSegment(const SegmentCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterSegment(CLI::App& app, const GlobalFlags& flags);

struct EvalSegmentOptions {
  std::filesystem::path pred, truth;
  bool json_only = false;
};
int RunEvalSegment(const EvalSegmentOptions& options, const GlobalFlags& flags, std::ostream& out);
// One row of the segmentation metrics table.
void PrintMetricsRow(std::ostream& out, const std::string& name, const SegmentMetrics& m);
Runner RegisterEval(CLI::App& app, const GlobalFlags& flags);

struct SnapCommandOptions {
  std::filesystem::path input;
  std::filesystem::path rooms;  // rooms.json or truth.json
  std::filesystem::path out;
  SnapOptions snap;
};
int RunSnap(const SnapCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterSnap(CLI::App& app, const GlobalFlags& flags);

struct BuildCommandOptions {
  std::filesystem::path input;  // a point cloud or mesh, or a 2D map (.yaml, .png, .pgm)
  std::filesystem::path out;
  std::optional<std::filesystem::path> rooms;  // skip segmentation, use these rooms
  EncoderSpec encoder;
  BuildOptions build;
  std::optional<std::filesystem::path> shape_prior;  // default: the shipped data/priors/room_shape.json
  bool no_shape_prior = false;
  bool ignore_labels = false;          // build as from an unlabelled scan
  std::optional<double> resolution_m;  // 2D maps without YAML
  std::optional<double> free_thresh;   // 2D maps: override the map's threshold
  SensorFrameOptions frame;
};
// What `openplace build` does up to the map, without printing: reads
// options.input (unless `cloud` is given: it is then converted to metres with
// z up as a read file would be), loads the shape prior, warns once when the
// rooms will be typed from their shape alone, and builds, into options.out
// (atomically) or, when it is empty, in memory without snapshots. The Python
// module's Map.build calls it too.
BuildingMap BuildFromInput(const BuildCommandOptions& options, std::optional<PointCloud> cloud,
                           const ProgressCallback& progress);
int RunBuild(const BuildCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterBuild(CLI::App& app, const GlobalFlags& flags);

struct EvalClassifyOptions {
  std::filesystem::path map;
  std::filesystem::path truth;
  std::string types;  // comma-separated list or a file with one type per line; empty = the map's vocabulary
  std::filesystem::path wordnet_dir;                 // for re-typing with another vocabulary
  std::optional<std::filesystem::path> calibration;  // re-fuse the type evidence with its fusion
  double min_iou = 0.5;
  bool json_only = false;
};
int RunEvalClassify(const EvalClassifyOptions& options, const GlobalFlags& flags, std::ostream& out);

struct CalibrateCommandOptions {
  std::vector<std::filesystem::path> maps;
  std::vector<std::filesystem::path> truth;  // one per map
  std::filesystem::path instructions;        // .jsonl file or directory
  std::filesystem::path out;
  std::filesystem::path wordnet_dir;
  std::string instruction_split = "all";  // all | fit | test (SelectInstructions)
  CalibrationOptions calibration;
};
int RunCalibrate(const CalibrateCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterCalibrate(CLI::App& app, const GlobalFlags& flags);

struct QueryCommandOptions {
  std::filesystem::path map;
  std::string instruction;
  std::optional<std::filesystem::path> calibration;  // default: the one shipped for the map's encoder and typing
  std::filesystem::path wordnet_dir;
  std::string model;  // overrides the CLIP model directory (or fetched repo id) stored in the map
  QueryOptions query;
  bool json = false;
};
// --randomized / --conservative / --tight (one of them): the kind of ACP and
// RAPS set. The function gives std::nullopt when none was given; the help
// names `default_kind`, what the command then uses.
std::function<std::optional<SetKind>()> AddSetKindFlags(CLI::App& app, const std::string& default_kind);
int RunQuery(const QueryCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterQuery(CLI::App& app, const GlobalFlags& flags);

struct ServeCommandOptions {
  std::vector<std::filesystem::path> maps;  // map directories, named by their directory name
  ServeOptions serve;
  std::filesystem::path wordnet_dir;
};
// Serves until SIGINT or SIGTERM (requests in flight finish); SIGHUP reloads
// every map. `ready`, when set, is called with the bound port.
int RunServe(const ServeCommandOptions& options, const GlobalFlags& flags, std::ostream& out,
             const std::function<void(int port)>& ready = {});
Runner RegisterServe(CLI::App& app, const GlobalFlags& flags);
// How serve and report load a map: its encoder (shared between maps of one
// identity) and the calibration shipped for it (none: top-1 only, with a warning).
MapLoader CliMapLoader(const std::filesystem::path& wordnet_dir);

struct ReportCommandOptions {
  std::vector<std::filesystem::path> maps;
  std::filesystem::path out;
  std::optional<std::filesystem::path> instructions;  // default: DefaultReportInstructions()
  int thumbnails = 3;                                 // views per room embedded as pictures
  std::filesystem::path wordnet_dir;
};
std::vector<std::string> DefaultReportInstructions();
// The map page as one file, with the answers to the instructions precomputed.
int RunReport(const ReportCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterReport(CLI::App& app, const GlobalFlags& flags);

struct ExportCommandOptions {
  std::filesystem::path map;
  std::string format;  // ros | geojson | svg
  std::filesystem::path out;
};
int RunExport(const ExportCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterExport(CLI::App& app, const GlobalFlags& flags);

struct ConformalCommandOptions {
  std::filesystem::path calibration_scores, test_scores;
  double alpha = 0.1;
  ConformalMethod method = ConformalMethod::kAcp;
  Coverage coverage = Coverage::kAll;
  RapsParams raps;
  SetKind sets = SetKind::kConservative;
  uint64_t seed = 1;
};
int RunConformal(const ConformalCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterConformal(CLI::App& app, const GlobalFlags& flags);

struct EvalSelectOptions {
  std::vector<std::filesystem::path> maps, truth;
  std::filesystem::path instructions, calibration;
  std::filesystem::path wordnet_dir;
  std::optional<double> alpha;       // default: the calibration's alpha*
  std::optional<Coverage> coverage;  // default: the calibration's
  std::optional<SetKind> sets;       // the kind of ACP and RAPS set; default: the calibration's
  std::string instruction_split = "all";
  std::filesystem::path out;  // CSV and PNG of the alpha sweep (default: beside the calibration)
  bool json_only = false;
};
int RunEvalSelect(const EvalSelectOptions& options, const GlobalFlags& flags, std::ostream& out);

struct ImportCommandOptions {
  std::string source;  // ipa | r2v | cubicasa
  std::filesystem::path input, out;
  bool openings = false;         // cubicasa: doors and windows from img_partition/
  bool open_boundaries = false;  // cubicasa: open connections where rooms meet without a wall
};
int RunImport(const ImportCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterImport(CLI::App& app, const GlobalFlags& flags);

struct EmbedCommandOptions {
  EncoderSpec encoder;
  std::vector<std::string> texts;
  std::vector<std::filesystem::path> images;
  bool as_view_classes = false;  // texts as class names a view shows (Encoder::EncodeViewTexts)
};
int RunEmbed(const EmbedCommandOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterEmbed(CLI::App& app, const GlobalFlags& flags);

struct ModelFetchOptions {
  std::string repo_id;
  FetchOptions fetch;  // endpoint and token from HF_ENDPOINT / HF_TOKEN
  bool json = false;
};
int RunModelFetch(const ModelFetchOptions& options, const GlobalFlags& flags, std::ostream& out);
Runner RegisterModel(CLI::App& app, const GlobalFlags& flags);

// --model may name a directory or a hub repository fetched before (ORG/NAME, looked up in the cache).
EncoderSpec ResolveModel(EncoderSpec spec);
// Where encoders keep what they derive from their data between runs (the
// lexical encoder's WordNet graph): $OPENPLACE_CACHE_DIR, else
// $XDG_CACHE_HOME/openplace, else ~/.cache/openplace; empty without HOME.
std::filesystem::path EncoderCacheDir();

// The encoder a map was built with: its name, and for weight-based encoders
// the model directory recorded in map.json (encoder.options.model).
std::unique_ptr<Encoder> EncoderForMap(const BuildingMap& map, const std::filesystem::path& wordnet_dir,
                                       const std::string& model_override = "");
// The shipped calibration for the map (CalibrationName), or `given`; read and
// checked against the map (FileError on a mismatch). `path_out` gets its path.
Calibration CalibrationForMap(const BuildingMap& map, const std::optional<std::filesystem::path>& given,
                              std::string* path_out = nullptr);

// Summary lines of a synthetic building (rooms by type, objects, points).
void PrintBuildingSummary(const synth::SynthResult& result, std::ostream& out);

}  // namespace openplace::cli
