// openplace: understand a building from a scan and go where a person asks.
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

// Every subcommand, with the function that runs it once parsed.
Runners RegisterSubcommands(CLI::App& app, const cli::GlobalFlags& flags) {
  Runners runners;
  auto add = [&](CLI::App* sub, cli::Runner runner) {
    sub->fallthrough();  // --quiet and --verbose work after the subcommand too
    runners[sub] = std::move(runner);
  };
  {
    CLI::App* sub = app.add_subcommand("synth", "Generate a synthetic building scan with ground truth");
    add(sub, cli::RegisterSynth(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("info", "Describe a point-cloud file: points, bounds, properties, labels");
    add(sub, cli::RegisterInfo(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("import", "Real floor plans (ipa, R2V, CubiCasa5K) as layouts for synth --layout");
    add(sub, cli::RegisterImport(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("features", "Room-shape features of layouts as CSV (training data of the shape prior)");
    add(sub, cli::RegisterFeatures(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("segment", "Split a scan or a 2D map into floors and room polygons");
    add(sub, cli::RegisterSegment(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("snap", "Render snapshots of every room from cameras inside it");
    add(sub, cli::RegisterSnap(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("build", "Segment, snap and encode a building into a map directory");
    add(sub, cli::RegisterBuild(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("embed", "Embed texts or images with an encoder (JSON: identity, dimension, vectors)");
    add(sub, cli::RegisterEmbed(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("model", "Get model weights: model fetch REPO_ID from the Hugging Face hub");
    add(sub, cli::RegisterModel(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("calibrate", "Calibrate conformal room selection on maps with ground truth");
    add(sub, cli::RegisterCalibrate(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("query", "The set of rooms that fit an instruction, with a coverage guarantee");
    add(sub, cli::RegisterQuery(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("serve", "Answer queries over HTTP for maps loaded once (JSON API and a map page)");
    add(sub, cli::RegisterServe(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("report", "The map page as one HTML file, with the answers to a few instructions");
    add(sub, cli::RegisterReport(*sub, flags));
  }
  {
    CLI::App* sub =
        app.add_subcommand("export", "A map for robot stacks: ROS map_server maps and goals, GeoJSON or SVG");
    add(sub, cli::RegisterExport(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("conformal", "ACP / CP / top-1 sets on plain score files (JSONL)");
    add(sub, cli::RegisterConformal(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("eval", "Evaluate a stage against ground truth");
    add(sub, cli::RegisterEval(*sub, flags));
  }
  {
    CLI::App* sub = app.add_subcommand("demo", "Run the pipeline on a built-in synthetic building");
    add(sub, cli::RegisterDemo(*sub, flags));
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

}  // namespace

int main(int argc, char** argv) {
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
