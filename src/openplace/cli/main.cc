// openplace: understand a building from a scan and go where a person asks.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <map>

#include "openplace/cli/commands.h"
#include "openplace/cli/terminal.h"
#include "openplace/util/error.h"
#include "openplace/util/memory.h"
#include "openplace/util/version.h"

namespace {
using namespace openplace;

using Runners = std::map<CLI::App*, cli::Runner>;

// Every subcommand, in the order --help lists them, with the function that
// registers its options and returns what runs it once parsed.
struct Subcommand {
  const char* name;
  const char* description;
  cli::Runner (*reg)(CLI::App&, const cli::GlobalFlags&);
};

Runners RegisterSubcommands(CLI::App& app, const cli::GlobalFlags& flags) {
  static const Subcommand kSubcommands[] = {
      {"synth", "Generate a synthetic building scan with ground truth", cli::RegisterSynth},
      {"info", "Describe a point-cloud file: points, bounds, properties, labels", cli::RegisterInfo},
      {"import", "Real floor plans (ipa, R2V, CubiCasa5K) as layouts for synth --layout", cli::RegisterImport},
      {"features", "Room-shape features of layouts as CSV (training data of the shape prior)", cli::RegisterFeatures},
      {"segment", "Split a scan or a 2D map into floors and room polygons", cli::RegisterSegment},
      {"snap", "Render snapshots of every room from cameras inside it", cli::RegisterSnap},
      {"build", "Segment, snap and encode a building into a map directory", cli::RegisterBuild},
      {"embed", "Embed texts or images with an encoder (JSON: identity, dimension, vectors)", cli::RegisterEmbed},
      {"model", "Get model weights: model fetch REPO_ID from the Hugging Face hub", cli::RegisterModel},
      {"calibrate", "Calibrate conformal room selection on maps with ground truth", cli::RegisterCalibrate},
      {"query", "The set of rooms that fit an instruction, with a coverage guarantee", cli::RegisterQuery},
      {"serve", "Answer queries over HTTP for maps loaded once (JSON API and a map page)", cli::RegisterServe},
      {"report", "The map page as one HTML file, with the answers to a few instructions", cli::RegisterReport},
      {"export", "A map for robot stacks: ROS map_server maps and goals, GeoJSON or SVG", cli::RegisterExport},
      {"conformal", "ACP / CP / top-1 sets on plain score files (JSONL)", cli::RegisterConformal},
      {"eval", "Evaluate a stage against ground truth", cli::RegisterEval},
      {"demo", "Run the pipeline on a built-in synthetic building", cli::RegisterDemo},
  };
  Runners runners;
  for (const Subcommand& s : kSubcommands) {
    CLI::App* sub = app.add_subcommand(s.name, s.description);
    sub->fallthrough();  // --quiet and --verbose work after the subcommand too
    runners[sub] = s.reg(*sub, flags);
  }
  return runners;
}

// A usage error: one line naming the command and its --help, exit 2 (errors
// while running exit 1). --help and --version print and exit 0.
int UsageError(CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return app.exit(e);
  std::string command = "openplace";
  for (const CLI::App* sub : app.get_subcommands()) command += " " + sub->get_name();
  std::fflush(stdout);
  std::fprintf(stderr, "%s: usage error: %s (see %s --help)\n", command.c_str(),
               cli::PrintableMessage(e.what()).c_str(), command.c_str());
  return 2;
}

// Runs the parsed subcommand; an error is one line on stderr and exit 1, an
// interruption exit 128 + the signal.
int RunSubcommand(CLI::App& app, const Runners& runners) {
  cli::InstallInterruptHandler();
  for (CLI::App* sub : app.get_subcommands()) {
    try {
      return runners.at(sub)();
    } catch (const cli::InterruptedError&) {
      std::fflush(stdout);
      std::fprintf(stderr, "openplace %s: interrupted; its unfinished outputs were removed\n", sub->get_name().c_str());
      return 128 + cli::InterruptSignal();
    } catch (const std::exception& e) {
      std::fflush(stdout);
      std::fprintf(stderr, "openplace %s: error: %s\n", sub->get_name().c_str(),
                   cli::PrintableMessage(e.what()).c_str());
      return 1;
    }
  }
  return 1;
}

// glibc serves blocks over 128 KB from fresh mappings and gives them back to
// the kernel when freed, so the next grid, sample or feature map of that size
// takes fresh pages. Where first touch is slow (2-3 ms per MB on this
// project's VMs) that was a fifth of `segment` on 10M points. Blocks up to
// 32 MB (glibc's largest threshold) now come from the heap, and up to 1 GB
// of freed heap is kept for reuse; larger blocks (a scan's points) are still
// mapped and returned. Peak memory can rise by what is kept (together with
// concurrent floors, 287 -> 351 MB on 10M points; docs/SEGMENTATION.md).
void KeepFreedMemoryForReuse() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  CLI::App app{"openplace: rooms from building scans, and the rooms that fit what a person asks for"};
  app.set_version_flag("--version", std::string("openplace ") + kVersion);
  app.require_subcommand(1);
  cli::GlobalFlags flags;
  app.add_flag("-q,--quiet", flags.quiet, "No progress and no informational messages")->configurable(false);
  app.add_flag("-v,--verbose", flags.verbose, "Debug messages");
  std::string max_memory;
  app.add_option("--max-memory", max_memory,
                 "Largest single allocation allowed, e.g. 8G or 512M (default: half of the physical memory, or 80 % of "
                 "ulimit -v when that is lower)");
  const Runners runners = RegisterSubcommands(app, flags);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return UsageError(app, e);
  }
  cli::InstallLogSink(flags);
  SetMemoryBudgetSettingName("--max-memory");
  if (!max_memory.empty()) {
    try {
      SetMemoryBudgetBytes(ParseByteSize(max_memory));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "openplace: usage error: --max-memory: %s\n", cli::PrintableMessage(e.what()).c_str());
      return 2;
    }
  }
  return RunSubcommand(app, runners);
}
