#include <chrono>
#include <iomanip>
#include <iostream>
#include <ostream>

#include "openplace/cli/commands.h"
#include "openplace/io/png.h"
#include "openplace/synth/topdown.h"

namespace openplace::cli {

// The main job on the built-in default. Until segmentation, detection and
// selection exist, this is: generate a synthetic two-floor building, write
// it with pictures, and summarise it.
int RunDemo(const DemoCommandOptions& options, const GlobalFlags& flags, std::ostream& out) {
  SynthCommandOptions synth;
  synth.out = options.out;
  synth.synth.seed = options.seed;
  synth.synth.plan.floors = 2;
  synth.synth.plan.rooms_per_floor = 9;
  synth.preview = true;
  out << "openplace demo: a synthetic 2-floor building (seed " << options.seed << ") in " << options.out.string() << "\n";
  GlobalFlags loud = flags;
  loud.quiet = false;  // the demo always prints its summary
  return RunSynth(synth, loud, out);
}

Runner RegisterDemo(CLI::App& app, const GlobalFlags& flags) {
  auto options = std::make_shared<DemoCommandOptions>();
  app.add_option("--out", options->out, "Output directory")->default_val("openplace-demo");
  app.add_option("--seed", options->seed, "Seed of the demo building")->default_val(7);
  return [options, &flags]() { return RunDemo(*options, flags, std::cout); };
}

}  // namespace openplace::cli
