#include <chrono>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "openplace/cli/commands.h"
#include "openplace/io/read.h"
#include "openplace/util/atomic_file.h"

namespace openplace::cli {

int RunSnap(const SnapCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  BuildingLayout layout = ReadLayout(options.rooms);
  SensorFrame frame;
  const PointCloud cloud = ReadCloudInWorldFrame(options.input, SensorFrameOptions{}, frame);
  TranslateLayout(layout, -cloud.offset);  // rooms.json is in the input's coordinates
  ProgressPrinter progress(flags);
  SnapOptions snap = options.snap;
  snap.progress = progress.Callback();
  nlohmann::json index = nlohmann::json::array();
  size_t views = 0, points = 0;
  int moved = 0;
  // The folder is written whole and swapped in (marker snapshots.json).
  ReplaceDirectory(options.out, "snapshots.json", [&](const std::filesystem::path& temp) {
    SnapRooms(cloud, layout, snap, [&](RoomSnapshots&& room) {
      WriteSnapshots(temp, room);
      nlohmann::json cams = nlohmann::json::array();
      for (const CameraPose& c : room.cameras.cameras) {
        const Eigen::Vector3d at = c.position.cast<double>() + cloud.offset;  // input coordinates
        cams.push_back({{"position", {at.x(), at.y(), at.z()}},
                        {"forward", {c.forward.x(), c.forward.y(), c.forward.z()}},
                        {"moved", c.moved}});
      }
      index.push_back({{"room", room.room_id},
                       {"floor", room.floor},
                       {"points", room.points},
                       {"point_spacing_m", room.point_spacing_m},
                       {"cameras", cams}});
      views += room.views.size();
      points += room.points;
      moved += room.cameras.moved;
    });
    progress.Finish();
    nlohmann::json doc = {{"fov_deg", snap.cameras.fov_deg},
                          {"width", snap.cameras.width},
                          {"height", snap.cameras.height},
                          {"rooms", index}};
    WriteFileAtomically(temp / "snapshots.json", doc.dump(1) + "\n");
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!flags.quiet) {
    out << "snapped " << index.size() << " rooms, " << views << " views (" << moved << " cameras moved inward), "
        << points << " room points, in " << std::fixed << std::setprecision(2) << seconds << " s\n";
    out.unsetf(std::ios::floatfield);
    out << "wrote " << options.out.string() << "/room<ID>_view<J>.png and snapshots.json\n";
  }
  return 0;
}

Runner RegisterSnap(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<SnapCommandOptions>();
  app.add_option("INPUT", options->input, "Point cloud or mesh (.ply, .pcd, .xyz)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--rooms", options->rooms, "rooms.json (openplace segment) or truth.json")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", options->out, "Output directory")->required();
  app.add_option("--views", options->snap.cameras.views, "Cameras per room")->capture_default_str();
  app.add_option("--fov", options->snap.cameras.fov_deg, "Horizontal field of view, degrees")->capture_default_str();
  app.add_option("--width", options->snap.cameras.width, "Image width, pixels")->capture_default_str();
  app.add_option("--height", options->snap.cameras.height, "Image height, pixels")->capture_default_str();
  app.add_option("--clearance", options->snap.cameras.clearance_m, "Camera distance from walls and furniture, m")
      ->capture_default_str();
  app.add_option("--threads", options->snap.threads, "Render threads (0 = all cores)")->capture_default_str();
  return [options, &flags]() { return RunSnap(*options, flags, std::cout); };
}

}  // namespace openplace::cli
