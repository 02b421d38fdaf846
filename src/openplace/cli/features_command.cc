#include <iomanip>
#include <iostream>
#include <sstream>

#include "openplace/cli/commands.h"
#include "openplace/detect/room_shape.h"
#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace::cli {

// The room-shape features of every room of some layouts, as CSV: what
// tools/train_room_shape.py trains the shape prior on.
int RunFeatures(const FeaturesCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  std::ostringstream csv;
  csv << std::setprecision(17);
  csv << "plan,room_id,floor,type,types";
  for (const auto& name : RoomShapeFeatureNames()) csv << "," << name;
  if (options.neighbours) csv << ",neighbour_ids";
  csv << "\n";
  size_t rooms = 0;
  for (const auto& path : options.layouts) {
    const BuildingLayout layout = ReadLayout(path);
    const auto features = RoomShapeFeatures(layout);
    const auto neighbours = options.neighbours ? RoomNeighbours(layout) : std::vector<std::vector<size_t>>();
    const std::string plan = path.stem().string();
    for (size_t i = 0; i < layout.rooms.size(); ++i) {
      const RoomInfo& room = layout.rooms[i];
      std::string types;
      for (const auto& t : room.types.empty() ? std::vector<std::string>{room.type} : room.types) {
        if (!types.empty()) types += "|";
        types += ShapePriorType(t);
      }
      csv << plan << "," << room.id << "," << room.floor << "," << ShapePriorType(room.type) << "," << types;
      for (const double v : features[i]) csv << "," << v;
      if (options.neighbours) {
        csv << ",";
        for (size_t k = 0; k < neighbours[i].size(); ++k) csv << (k ? " " : "") << layout.rooms[neighbours[i][k]].id;
      }
      csv << "\n";
      ++rooms;
    }
  }
  if (options.out.empty()) {
    out << csv.str();
  } else {
    WriteFileAtomically(options.out, csv.str());
    if (!flags.quiet) std::cerr << "wrote " << rooms << " rooms to " << options.out.string() << "\n";
  }
  return 0;
}

Runner RegisterFeatures(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<FeaturesCommandOptions>();
  app.add_option("LAYOUT", options->layouts, "Layouts (truth.json, rooms.json or imported plans)")
      ->required()
      ->expected(1, -1)
      ->check(CLI::ExistingFile);
  app.add_option("--out", options->out, "CSV to write (default: stdout)");
  app.add_flag("--neighbours", options->neighbours,
               "Add a last column, neighbour_ids: the ids of each room's neighbours, space-separated");
  return [options, &flags]() { return RunFeatures(*options, flags, std::cout); };
}

}  // namespace openplace::cli
