// End-to-end tests of the openplace binary: exit codes, messages, outputs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "openplace/cli/commands.h"
#include "openplace/cli/shipped_data.h"
#include "openplace/eval/classify_metrics.h"
#include "openplace/geometry/polygon.h"
#include "openplace/io/layout.h"
#include "openplace/io/ply.h"
#include "openplace/io/png.h"
#include "openplace/io/read.h"
#include "openplace/segment/segment.h"
#include "openplace/testing/test_util.h"
#include "openplace/testing/wordnet.h"
#include "openplace/util/atomic_file.h"

#include <nlohmann/json.hpp>
#if OPENPLACE_HAVE_HTTPLIB
#include "openplace/hub/fake_hub.h"
#endif

namespace openplace::cli {
namespace {
namespace fs = std::filesystem;

struct ProcessResult {
  int code = -1;
  std::string out, err;
};

// Runs the binary with `args`; `env` ("NAME=value ...") is put before the command.
ProcessResult Openplace(const std::string& args, const std::string& env = "") {
  const fs::path err_file = fs::temp_directory_path() / ("openplace_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = env + std::string(OPENPLACE_BINARY) + " " + args + " 2>" + err_file.string() + " </dev/null";
  ProcessResult run;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) run.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  run.err = ss.str();
  fs::remove(err_file);
  return run;
}

fs::path Scratch() { return testing_util::ScratchDir(); }

// A 2D map of occupied cells with the given free boxes {x0, y0, x1, y1} (pixels, end exclusive).
Image8 PlanImage(int width, int height, const std::vector<std::array<int, 4>>& free_boxes) {
  Image8 img(width, height, 1, 0);
  for (const auto& [x0, y0, x1, y1] : free_boxes) {
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) img.at(x, y) = 255;
    }
  }
  return img;
}

TEST(Cli, HelpListsTheSubcommands) {
  const ProcessResult r = Openplace("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* sub : {"synth", "info", "demo"}) EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
  EXPECT_EQ(Openplace("synth --help").code, 0);
  EXPECT_NE(Openplace("").code, 0);  // a subcommand is required
}

// What a new user sees first: the demo answers each of its three
// instructions with 1 to 4 rooms, a guarantee of at least 70 % that one
// sentence states, and at least one room of a fitting type in the set (its
// truth line). Segmented once: the open-plan notes are not printed twice.
TEST(Cli, DemoAnswersWithAFewRoomsAndARightOne) {
  const fs::path dir = Scratch();
  const ProcessResult r = Openplace("demo --out " + (dir / "demo").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::pair<std::string, std::vector<std::string>>> asked = {
      {"\"I'm feeling hungry\"", {"kitchen", "dining room"}},
      {"\"I need to use the toilet\"", {"bathroom"}},
      {"\"time to sleep\"", {"bedroom"}}};
  for (const auto& [instruction, fits] : asked) {
    const size_t at = r.out.find(instruction + ": ");
    ASSERT_NE(at, std::string::npos) << instruction << "\n" << r.out;
    const std::string answer = r.out.substr(at, r.out.find("\n\n", at) - at);
    const int rooms = std::stoi(answer.substr(instruction.size() + 2));
    EXPECT_GE(rooms, 1) << answer;
    EXPECT_LE(rooms, 4) << answer;
    const size_t p = answer.find("With probability at least ");
    ASSERT_NE(p, std::string::npos) << answer;
    EXPECT_GE(std::stoi(answer.substr(p + 26)), 70) << answer;
    const size_t truth = answer.find("(truth: ");
    ASSERT_NE(truth, std::string::npos) << answer;
    const std::string truth_line = answer.substr(truth, answer.find(')', truth) - truth);
    EXPECT_TRUE(std::any_of(fits.begin(), fits.end(), [&](const std::string& t) {
      return truth_line.find("=" + t) != std::string::npos;
    })) << answer;
  }
  // What segment has said, the quiet build (told the frame) does not say again.
  std::map<std::string, int> notes;
  int frame_lines = 0;
  std::istringstream err(r.err);
  for (std::string line; std::getline(err, line);) {
    if (line.find("open-plan region split") != std::string::npos) ++notes[line];
    frame_lines += line.find("input frame:") != std::string::npos;
  }
  for (const auto& [line, times] : notes) EXPECT_EQ(times, 1) << line;
  EXPECT_EQ(frame_lines, 1) << r.err;
}

TEST(Cli, SynthThenInfoRoundTrip) {
  const fs::path dir = Scratch();
  const ProcessResult synth =
      Openplace("synth --seed 2 --points 20000 --rooms-per-floor 6 --out " + (dir / "b").string() + " --quiet");
  ASSERT_EQ(synth.code, 0) << synth.err;
  EXPECT_TRUE(synth.out.empty()) << "--quiet prints nothing: " << synth.out;
  EXPECT_TRUE(synth.err.empty()) << synth.err;
  for (const char* f : {"scan.ply", "scan.labels.json", "truth.json"}) EXPECT_TRUE(fs::exists(dir / "b" / f)) << f;
  EXPECT_EQ(ReadLayout(dir / "b" / "truth.json").rooms.size(), 6u);
  const ProcessResult info = Openplace("info " + (dir / "b" / "scan.ply").string());
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("points: 20000"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("wall"), std::string::npos);
  // The library entry point gives the same answer without a process.
  std::ostringstream out;
  RunInfo({dir / "b" / "scan.ply", true}, GlobalFlags{}, out);
  EXPECT_NE(out.str().find("\"points\": 20000"), std::string::npos);
}

TEST(Cli, ErrorsAreOneLineNonZeroAndNameTheFile) {
  const fs::path dir = Scratch();
  const ProcessResult missing = Openplace("info " + (dir / "nope.ply").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("nope.ply"), std::string::npos) << missing.err;
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;

  std::ofstream(dir / "bad.json") << "{\"rooms\": [{\"id\": 1, \"polygon\": [[0, 0], [1, 0]]}]}";
  const ProcessResult bad =
      Openplace("synth --layout " + (dir / "bad.json").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("polygon"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "o" / "scan.ply")) << "nothing is written on error";

  EXPECT_NE(Openplace("synth --out x --points 10 --density 5").code, 0);  // mutually exclusive
  EXPECT_NE(Openplace("synth --out x --floors 9").code, 0);

  // The memory budget: work over it is a one-line error naming the file and
  // the limit; a malformed size is refused.
  ASSERT_EQ(Openplace("synth --quiet --points 200000 --rooms-per-floor 4 --out " + (dir / "s").string()).code, 0);
  const ProcessResult budget =
      Openplace("--max-memory 2M segment " + (dir / "s" / "scan.ply").string() + " --out " + (dir / "seg").string());
  EXPECT_EQ(budget.code, 1);
  EXPECT_NE(budget.err.find("scan.ply: reading 200000 vertices would need"), std::string::npos) << budget.err;
  EXPECT_NE(budget.err.find("memory budget of 0.00 GB (set by --max-memory)"), std::string::npos) << budget.err;
  EXPECT_FALSE(fs::exists(dir / "seg"));
  const ProcessResult size = Openplace("--max-memory 8X info " + (dir / "s" / "scan.ply").string());
  EXPECT_EQ(size.code, 2);  // a usage error
  EXPECT_NE(size.err.find("--max-memory"), std::string::npos) << size.err;
  EXPECT_EQ(Openplace("info --max-memory 1G " + (dir / "s" / "scan.ply").string()).code, 0);
}

TEST(Cli, UsageErrorsExitTwoOnOneLineAndInputBytesAreEscaped) {
  const fs::path dir = Scratch();
  // Option-parser errors: exit 2, one line that names the command and its help.
  for (const std::string& args :
       {std::string("build ") + (dir / "nothere.ply").string(), std::string("segment --bogus x"), std::string("query"),
        std::string("--max-memory 3Q info x"), std::string("")}) {
    const ProcessResult r = Openplace(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("usage error"), std::string::npos) << r.err;
  }
  EXPECT_NE(Openplace("segment --bogus x").err.find("see openplace segment --help"), std::string::npos);
  EXPECT_EQ(Openplace("--help").code, 0);
  // A header with an escape sequence and a byte that is not UTF-8: the
  // message quotes them escaped, on one line, without the raw bytes.
  testing_util::WriteBytes(dir / "fmt.ply",
                           "ply\nformat asc\x1b[31mii\xff 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  const ProcessResult fmt = Openplace("info " + (dir / "fmt.ply").string());
  EXPECT_EQ(fmt.code, 1);
  EXPECT_NE(fmt.err.find("asc\\x1B[31mii\\xFF"), std::string::npos) << fmt.err;
  EXPECT_EQ(fmt.err.find('\x1b'), std::string::npos);
  EXPECT_EQ(fmt.err.find('\xff'), std::string::npos);
  // JSON errors name the file and the problem, not the parser's internal tag.
  testing_util::WriteBytes(dir / "rooms.json", "{\"rooms\": [\x01");
  const ProcessResult json = Openplace("snap --rooms " + (dir / "rooms.json").string() + " " +
                                       (dir / "fmt.ply").string() + " --out " + (dir / "s").string());
  EXPECT_EQ(json.code, 1);
  EXPECT_NE(json.err.find("rooms.json"), std::string::npos) << json.err;
  EXPECT_EQ(json.err.find("json.exception"), std::string::npos) << json.err;
  EXPECT_EQ(std::count(json.err.begin(), json.err.end(), '\n'), 1) << json.err;
}

// The library refuses an open server without a token in its own terms; the
// command says it in its flags, before loading any map.
TEST(Cli, ServingOffLoopbackWithoutATokenNamesTheFlags) {
  const ProcessResult open = Openplace("serve " + Scratch().string() + " --host 0.0.0.0 --port 0");
  EXPECT_EQ(open.code, 1) << open.err;
  EXPECT_NE(open.err.find("--token TOKEN"), std::string::npos) << open.err;
  EXPECT_NE(open.err.find("--insecure"), std::string::npos) << open.err;
  EXPECT_EQ(std::count(open.err.begin(), open.err.end(), '\n'), 1) << open.err;
}

TEST(Cli, AnInterruptedBuildRemovesItsTemporaryMapAndExits130) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  ASSERT_EQ(
      Openplace("synth --quiet --seed 3 --points 1500000 --rooms-per-floor 10 --out " + (dir / "b").string()).code, 0);
  const std::string scan = (dir / "b" / "scan.ply").string(), out = (dir / "m").string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(OPENPLACE_BINARY, OPENPLACE_BINARY, "build", scan.c_str(), "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait (at most 60 s) until the build is writing its temporary map.
  const auto temporaries = [&] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().rfind(".m.tmp-", 0) == 0;
    return n;
  };
  int status = 0;
  bool running = true;
  for (int i = 0; i < 6000 && temporaries() == 0; ++i) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      running = false;
      break;
    }
    ::usleep(10000);
  }
  ASSERT_TRUE(running) << "the build ended before it could be interrupted";
  ASSERT_EQ(temporaries(), 1);
  ::kill(pid, SIGINT);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(temporaries(), 0);
  EXPECT_FALSE(fs::exists(dir / "m"));
}

TEST(Cli, BadInputsFailCleanly) {
  // tests/data/bad/ (tests/scripts/make_bad_inputs.py): inputs that once
  // crashed, hung, ate memory or gave wrong answers, each with the command to
  // run, the exit code it must give and what its message must say.
  const fs::path bad = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "bad";
  const auto manifest = nlohmann::json::parse(ReadFileToString(bad / "manifest.json"));
  const fs::path dir = Scratch();
  ASSERT_GE(manifest["cases"].size(), 10u);
  int n = 0;
  for (const auto& c : manifest["cases"]) {
    const std::string file = (bad / c["file"].get<std::string>()).string();
    const fs::path out = dir / ("out" + std::to_string(n++));
    std::string command = c["command"].get<std::string>();
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{file}", file}, {"{out}", out.string()}}) {
      for (size_t at = command.find(key); at != std::string::npos; at = command.find(key))
        command.replace(at, key.size(), value);
    }
    const ProcessResult r = Openplace(command);
    const std::string what = c["file"].get<std::string>() + " (" + c["why"].get<std::string>() + "): " + r.err;
    EXPECT_EQ(r.code, c["exit"].get<int>()) << what;
    EXPECT_NE((r.out + r.err).find(c["message"].get<std::string>()), std::string::npos) << what << r.out;
    if (r.code != 0) {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what;
      EXPECT_FALSE(fs::exists(out)) << what;
    }
  }
  // Nothing half-written beside the outputs.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Cli, AnAddressSpaceLimitSetsTheBudgetAndTheMessageSaysSo) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers reserve terabytes of address space: no process starts under ulimit -v";
#endif
  // Under ulimit -v 400 MB the budget is 80 % of it: a mesh whose sampling needs 5.8 GB is refused before
  // anything is allocated, naming the limit, while a small scan still reads.
  const fs::path bad = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "bad";
  const fs::path dir = Scratch();
  const ProcessResult mesh = Openplace(
      "segment " + (bad / "mesh_huge_triangle.ply").string() + " --out " + (dir / "m").string(), "ulimit -v 400000; ");
  EXPECT_EQ(mesh.code, 1) << mesh.err;
  EXPECT_NE(mesh.err.find("over the memory budget of 0.33 GB (80 % of the address-space limit, ulimit -v"),
            std::string::npos)
      << mesh.err;
  EXPECT_FALSE(fs::exists(dir / "m"));
  EXPECT_EQ(Openplace("info " + (bad / "ply_non_finite.ply").string(), "ulimit -v 400000; ").code, 0);
}

TEST(Cli, SegmentThenEvalOnASyntheticBuilding) {
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 5 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code,
            0);
  const ProcessResult seg =
      Openplace("segment " + (dir / "b" / "scan.ply").string() + " --out " + (dir / "s").string());
  ASSERT_EQ(seg.code, 0) << seg.err;
  EXPECT_NE(seg.out.find("rooms:"), std::string::npos);
  for (const char* f : {"rooms.json", "floor0_rooms.png", "floor0_overlay.png", "floor0_border.png"}) {
    EXPECT_TRUE(fs::exists(dir / "s" / f)) << f;
  }
  const ProcessResult eval = Openplace("eval segment --json --pred " + (dir / "s" / "rooms.json").string() +
                                       " --truth " + (dir / "b" / "truth.json").string());
  ASSERT_EQ(eval.code, 0) << eval.err;
  const auto j = nlohmann::json::parse(eval.out);
  EXPECT_GE(j["overall"]["miou"].get<double>(), 0.5);
  EXPECT_EQ(j["overall"]["truth"].get<int>(), 6);
  // The command uses the library's defaults with the shipped data: same rooms as SegmentPointCloud.
  SegmentOptions defaults;
  cli::UseShippedRegionNet(defaults);
  cli::UseCatalogueRoomContents(defaults);
  const Segmentation direct = SegmentPointCloud(ReadPointCloud(dir / "b" / "scan.ply"), defaults);
  EXPECT_EQ(ReadLayout(dir / "s" / "rooms.json").rooms.size(), direct.layout.rooms.size());
  EXPECT_EQ(j["overall"]["predicted"].get<int>(), static_cast<int>(direct.layout.rooms.size()));
  // Bad input: a missing file and an absurd cell size are one-line errors.
  EXPECT_EQ(Openplace("segment " + (dir / "none.ply").string() + " --out " + (dir / "x").string()).code, 1);
  const ProcessResult cell =
      Openplace("segment " + (dir / "b" / "scan.ply").string() + " --cell-size 0 --out " + (dir / "y").string());
  EXPECT_EQ(cell.code, 1);
  EXPECT_NE(cell.err.find("cell size"), std::string::npos) << cell.err;
  EXPECT_FALSE(fs::exists(dir / "y" / "rooms.json"));
  // The library names the option (maps.cell_m); the command line says the flag.
  SegmentOptions small_grid;
  small_grid.maps.max_cells_per_side = 50;
  try {
    SegmentPointCloud(ReadPointCloud(dir / "b" / "scan.ply"), small_grid);
    ADD_FAILURE() << "a 50-cell grid cannot hold the building";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("use a larger cell size (maps.cell_m)"), std::string::npos) << e.what();
    const std::string cli = cli::PrintableMessage(e.what());
    EXPECT_NE(cli.find("use a larger --cell-size"), std::string::npos) << cli;
    EXPECT_EQ(cli.find("maps.cell_m"), std::string::npos) << cli;
  }
}

// The front ends find the shipped data (here: the source tree the binary was
// built from) and pass it to the library, which reads only given paths.
TEST(Cli, ShippedDataIsFoundAndGivenToTheLibrary) {
  ASSERT_TRUE(cli::ShippedCalibration("lexical").has_value());
  EXPECT_TRUE(cli::ShippedCalibration("lexical-shape").has_value());
  EXPECT_FALSE(cli::ShippedCalibration("no-such-encoder").has_value());
  ASSERT_TRUE(cli::ShippedShapePrior().has_value());
  EXPECT_EQ(cli::ShippedShapePrior()->filename(), "room_shape.json");
  SegmentOptions o;
  cli::UseShippedRegionNet(o);
  EXPECT_EQ(o.region_model.empty(), !cli::ShippedRegionNet().has_value());
  SegmentOptions given;
  given.region_model = "mine.safetensors";
  cli::UseShippedRegionNet(given);
  EXPECT_EQ(given.region_model, "mine.safetensors");
  SegmentOptions geometric;
  geometric.detector_kind = DetectorKind::kGeometric;
  cli::UseShippedRegionNet(geometric);
  EXPECT_TRUE(geometric.region_model.empty());
  // The room contents of open-plan splits: the catalogue's expected counts.
  cli::UseCatalogueRoomContents(o);
  ASSERT_EQ(o.room_contents.expected_count.count("kitchen"), 1u);
  EXPECT_DOUBLE_EQ(o.room_contents.expected_count.at("kitchen").at("stove"), 1.0);
  EXPECT_GT(o.room_contents.expected_count.at("dining room").at("chair"), 4.0);
  SegmentOptions off;
  off.open_plan.enabled = false;
  cli::UseCatalogueRoomContents(off);
  EXPECT_TRUE(off.room_contents.empty());
}

TEST(Cli, AnOpenPlanKitchenBecomesTwoRoomsUnlessAskedNotTo) {
  const fs::path dir = Scratch();
  // Seed 603: an open-plan kitchen and dining room on the ground floor.
  ASSERT_EQ(Openplace("synth --quiet --seed 603 --floors 2 --out " + (dir / "b").string()).code, 0);
  const std::string scan = (dir / "b" / "scan.ply").string();
  ASSERT_EQ(Openplace("segment --quiet " + scan + " --out " + (dir / "split").string()).code, 0);
  ASSERT_EQ(Openplace("segment --quiet " + scan + " --no-open-plan-split --out " + (dir / "whole").string()).code, 0);
  const BuildingLayout split = ReadLayout(dir / "split" / "rooms.json");
  const BuildingLayout whole = ReadLayout(dir / "whole" / "rooms.json");
  EXPECT_EQ(split.rooms.size(), whole.rooms.size() + 1);
  const std::string notes = split.metadata.at("notes").dump();
  EXPECT_NE(notes.find("open-plan region split along"), std::string::npos) << notes;
  EXPECT_NE(notes.find("kitchen part"), std::string::npos) << notes;
  EXPECT_EQ(whole.metadata.at("notes").dump().find("open-plan"), std::string::npos);
}

// segment --rooms keeps the rooms it is given and finds their doors and open
// connections: the truth's rooms come back unchanged, with doors and an open
// connection where the truth has them (not the ones the file lists, which
// are dropped first), and a 2D map is refused, with nothing written.
TEST(Cli, SegmentWithGivenRoomsFindsTheirDoors) {
  const fs::path dir = Scratch();
  // Seed 32: an open kitchen (rooms 1 and 2 meet without a wall).
  ASSERT_EQ(Openplace("synth --quiet --seed 32 --points 400000 --rooms-per-floor 7 --out " + (dir / "b").string()).code,
            0);
  const BuildingLayout truth = ReadLayout(dir / "b" / "truth.json");
  BuildingLayout given = truth;  // with a door and an open connection no scan shows, which must not survive
  DoorInfo listed;
  listed.room_a = truth.rooms[0].id;
  listed.position = {100, 100};
  given.doors.push_back(listed);
  DoorInfo open_plan = listed;
  open_plan.room_b = truth.rooms[1].id;
  open_plan.position = {-100, -100};
  open_plan.open = true;
  given.doors.push_back(open_plan);
  WriteLayout(dir / "given.json", given);
  const ProcessResult seg = Openplace("segment --quiet " + (dir / "b" / "scan.ply").string() + " --rooms " +
                                      (dir / "given.json").string() + " --out " + (dir / "s").string());
  ASSERT_EQ(seg.code, 0) << seg.err;
  const BuildingLayout found = ReadLayout(dir / "s" / "rooms.json");
  ASSERT_EQ(found.rooms.size(), truth.rooms.size());
  for (size_t i = 0; i < truth.rooms.size(); ++i) {
    EXPECT_EQ(found.rooms[i].id, truth.rooms[i].id);
    ASSERT_EQ(found.rooms[i].polygon.size(), truth.rooms[i].polygon.size());
    for (size_t k = 0; k < truth.rooms[i].polygon.size(); ++k)
      EXPECT_LT((found.rooms[i].polygon[k] - truth.rooms[i].polygon[k]).norm(), 1e-6);
  }
  EXPECT_EQ(found.metadata.value("openings", ""), "lintels");
  int between = 0, matched = 0;
  for (const DoorInfo& d : truth.doors) {
    if (d.open || d.room_b == 0) continue;
    ++between;
    matched += std::any_of(found.doors.begin(), found.doors.end(), [&](const DoorInfo& m) {
      return std::minmax(m.room_a, m.room_b) == std::minmax(d.room_a, d.room_b) &&
             (m.position - d.position).norm() < 0.5;
    });
  }
  ASSERT_GT(between, 3);
  EXPECT_GE(matched, between - 1) << matched << " of " << between;
  EXPECT_LE(found.doors.size(), truth.doors.size() + 3);
  for (const DoorInfo& m : found.doors) EXPECT_LT(m.position.norm(), 50) << "a listed door or opening was kept";
  int open_truth = 0, open_found = 0;
  for (const DoorInfo& d : truth.doors) {
    if (!d.open) continue;
    ++open_truth;
    open_found += std::any_of(found.doors.begin(), found.doors.end(), [&](const DoorInfo& m) {
      return m.open && std::minmax(m.room_a, m.room_b) == std::minmax(d.room_a, d.room_b) &&
             (m.position - d.position).norm() < 0.5;
    });
  }
  EXPECT_EQ(open_truth, 1);
  EXPECT_EQ(open_found, open_truth);
  EXPECT_EQ(std::count_if(found.doors.begin(), found.doors.end(), [](const DoorInfo& m) { return m.open; }), 1);

  WritePng(dir / "map.png", PlanImage(60, 40, {{2, 2, 58, 38}}));
  const ProcessResult map = Openplace("segment --resolution 0.05 " + (dir / "map.png").string() + " --rooms " +
                                      (dir / "s" / "rooms.json").string() + " --out " + (dir / "m").string());
  EXPECT_EQ(map.code, 1);
  EXPECT_NE(map.err.find("2D map"), std::string::npos) << map.err;
  EXPECT_FALSE(fs::exists(dir / "m" / "rooms.json"));
}

TEST(Cli, EachDetectorSegmentsAndRecordsItsName) {
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 5 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code,
            0);
  const std::string scan = (dir / "b" / "scan.ply").string();
  const std::string fixture =
      (fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "region_net" / "fixture.safetensors").string();
  auto segment = [&](const std::string& name, const std::string& args) {
    const ProcessResult run = Openplace("segment --quiet " + scan + " --out " + (dir / name).string() + " " + args);
    EXPECT_EQ(run.code, 0) << args << ": " << run.err;
    return ReadLayout(dir / name / "rooms.json");
  };
  const BuildingLayout geometric = segment("g", "--detector geometric");
  EXPECT_EQ(geometric.metadata.at("detector"), "geometric");
  // auto: fused on a scan where the network is installed (it is in the source tree).
  EXPECT_EQ(segment("a", "").metadata.at("detector"), cli::ShippedRegionNet() ? "fused" : "geometric");
  // The fixture network is random: what it finds says nothing, but the
  // command goes through, records the detector, and fused with a boundary
  // threshold no cell reaches (P(boundary) + P(door) <= 1) and without the
  // extents is geometric.
  EXPECT_EQ(segment("l", "--detector learned --region-model " + fixture).metadata.at("detector"), "learned");
  const BuildingLayout fused =
      segment("f", "--detector fused --fused-boundary 1 --no-fused-extent --region-model " + fixture);
  EXPECT_EQ(fused.metadata.at("detector"), "fused");
  ASSERT_EQ(fused.rooms.size(), geometric.rooms.size());
  for (size_t i = 0; i < fused.rooms.size(); ++i) EXPECT_EQ(fused.rooms[i].polygon, geometric.rooms[i].polygon) << i;
  // A missing network and an unknown detector are one-line errors.
  const ProcessResult missing = Openplace("segment " + scan + " --detector learned --region-model " +
                                          (dir / "none.safetensors").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("none.safetensors"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "x" / "rooms.json"));
  EXPECT_EQ(Openplace("segment " + scan + " --detector neural --out " + (dir / "y").string()).code, 2);
  // The shipped network, where it is installed, finds the rooms of a
  // building it was not trained on (synthetic plans are never in its data).
  if (cli::ShippedRegionNet()) {
    for (const char* kind : {"learned", "fused"}) {
      segment(kind, std::string("--detector ") + kind);
      const ProcessResult eval = Openplace("eval segment --json --pred " + (dir / kind / "rooms.json").string() +
                                           " --truth " + (dir / "b" / "truth.json").string());
      ASSERT_EQ(eval.code, 0) << eval.err;
      EXPECT_GE(nlohmann::json::parse(eval.out)["overall"]["miou"].get<double>(), 0.5) << kind;
    }
  }
}

TEST(Cli, AYUpMillimetreScanIsConvertedAndSaysSoEvenWhenQuiet) {
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 5 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code,
            0);
  PointCloud cloud = ReadPointCloud(dir / "b" / "scan.ply");
  for (Eigen::Vector3f& p : cloud.positions) p = Eigen::Vector3f(p.x(), p.z(), -p.y()) * 1000.0f;  // y up, mm
  WritePly(dir / "ymm.ply", cloud);
  const ProcessResult seg =
      Openplace("segment --quiet " + (dir / "ymm.ply").string() + " --out " + (dir / "s").string());
  ASSERT_EQ(seg.code, 0) << seg.err;
  EXPECT_NE(seg.err.find("y up (detected), millimetres (detected"), std::string::npos) << seg.err;
  const BuildingLayout rooms = ReadLayout(dir / "s" / "rooms.json");
  EXPECT_EQ(rooms.metadata["input_frame"]["up"], "y");
  EXPECT_EQ(rooms.metadata["input_frame"]["units"], "mm");
  const ProcessResult eval = Openplace("eval segment --json --pred " + (dir / "s" / "rooms.json").string() +
                                       " --truth " + (dir / "b" / "truth.json").string());
  ASSERT_EQ(eval.code, 0) << eval.err;
  EXPECT_GE(nlohmann::json::parse(eval.out)["overall"]["miou"].get<double>(), 0.5);
  // Forced, the same file in the wrong frame is taken as given, and an unknown unit is a one-line error.
  const ProcessResult forced =
      Openplace("segment " + (dir / "ymm.ply").string() + " --up y --units mm --out " + (dir / "f").string());
  ASSERT_EQ(forced.code, 0) << forced.err;
  EXPECT_NE(forced.err.find("y up (given), millimetres (given)"), std::string::npos) << forced.err;
  const ProcessResult bad =
      Openplace("segment " + (dir / "ymm.ply").string() + " --units inch --out " + (dir / "g").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("units must be"), std::string::npos) << bad.err;
  // Re-segmenting into the same folder leaves nothing stale, a foreign folder is refused.
  const ProcessResult again =
      Openplace("segment --quiet " + (dir / "ymm.ply").string() + " --out " + (dir / "s").string());
  ASSERT_EQ(again.code, 0) << again.err;
  const ProcessResult foreign =
      Openplace("segment --quiet " + (dir / "ymm.ply").string() + " --out " + (dir / "b").string());
  EXPECT_EQ(foreign.code, 1);
  EXPECT_NE(foreign.err.find("not an earlier output"), std::string::npos) << foreign.err;
  EXPECT_TRUE(fs::exists(dir / "b" / "truth.json"));
}

TEST(Cli, ASurveyScanFarFromTheOriginComesBackInItsOwnCoordinates) {
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 5 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code,
            0);
  const PointCloud cloud = ReadPointCloud(dir / "b" / "scan.ply");
  const Eigen::Vector3d offset(651234.25, 5412345.5, 0.0);  // UTM-like eastings and northings
  {
    std::ofstream xyz(dir / "survey.xyz");
    char line[160];
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d p = cloud.positions[i].cast<double>() + offset;
      std::snprintf(line, sizeof line, "%.4f %.4f %.4f %d %d %d %d\n", p.x(), p.y(), p.z(), cloud.colors[i].r,
                    cloud.colors[i].g, cloud.colors[i].b, cloud.labels[i]);
      xyz << line;
    }
  }
  BuildingLayout truth = ReadLayout(dir / "b" / "truth.json");
  TranslateLayout(truth, offset);
  WriteLayout(dir / "survey_truth.json", truth);
  const ProcessResult near =
      Openplace("segment --quiet " + (dir / "b" / "scan.ply").string() + " --out " + (dir / "near").string());
  const ProcessResult far = Openplace("segment " + (dir / "survey.xyz").string() + " --out " + (dir / "far").string());
  ASSERT_EQ(near.code, 0) << near.err;
  ASSERT_EQ(far.code, 0) << far.err;
  EXPECT_NE(far.err.find("far from the origin"), std::string::npos) << far.err;
  const BuildingLayout a = ReadLayout(dir / "near" / "rooms.json"), b = ReadLayout(dir / "far" / "rooms.json");
  EXPECT_EQ(b.metadata["offset_m"][0].get<double>(), std::round(offset.x() + cloud.positions[0].x()));
  ASSERT_EQ(a.rooms.size(), b.rooms.size());
  for (const RoomInfo& room : b.rooms) {
    // The same room (ids may be numbered in another order).
    double nearest = 1e9;
    for (const RoomInfo& other : a.rooms) {
      nearest = std::min(nearest, (Centroid(room.polygon) - Centroid(other.polygon) - offset.head<2>()).norm());
    }
    EXPECT_LT(nearest, 0.03) << room.id;
  }
  auto miou = [&](const fs::path& pred, const fs::path& t) {
    const ProcessResult e = Openplace("eval segment --json --pred " + pred.string() + " --truth " + t.string());
    EXPECT_EQ(e.code, 0) << e.err;
    return nlohmann::json::parse(e.out)["overall"]["miou"].get<double>();
  };
  EXPECT_NEAR(miou(dir / "far" / "rooms.json", dir / "survey_truth.json"),
              miou(dir / "near" / "rooms.json", dir / "b" / "truth.json"), 0.02);
  // A map built from it has its goals in the survey's coordinates too, and
  // snapshots of given rooms (in those coordinates) see the rooms.
  ASSERT_EQ(Openplace("build --quiet --views 2 --no-snapshots " + (dir / "survey.xyz").string() + " --rooms " +
                      (dir / "survey_truth.json").string() + " --out " + (dir / "map").string())
                .code,
            0);
  const auto map = nlohmann::json::parse(ReadFileToString(dir / "map" / "map.json"));
  for (const auto& room : map["rooms"]) {
    const Vec2 goal(room["goal"][0].get<double>(), room["goal"][1].get<double>());
    const RoomInfo* t = truth.FindRoom(room["id"].get<int>());
    ASSERT_NE(t, nullptr);
    EXPECT_TRUE(PointInPolygon(t->polygon, goal)) << room["id"];
    EXPECT_GT(room["points"].get<int>(), 0) << room["id"];
  }
}

TEST(Cli, SegmentMapThresholdsDecideWhatIsFree) {
  // Two 4 m x 4 m rooms side by side, the walls drawn in light grey (224) as some ipa maps do, with a
  // 0.9 m door: ROS's default free_thresh (0.196) reads the walls as free space, so the two rooms and the
  // walls become one region; --free-thresh 0.02 (only grey >= 250 is free) keeps the walls.
  const fs::path dir = Scratch();
  const int w = 200, h = 100;  // 0.05 m per pixel
  Image8 map(w, h, 1, 180);    // unknown background
  for (int y = 5; y < h - 5; ++y) {
    for (int x = 5; x < w - 5; ++x) map.at(x, y) = (x < 10 || x >= w - 10 || y < 10 || y >= h - 10) ? 224 : 255;
  }
  for (int y = 10; y < h - 10; ++y) {
    for (int x = 97; x < 103; ++x) map.at(x, y) = (y >= 40 && y < 58) ? 255 : 224;
  }
  WritePng(dir / "map.png", map);
  const auto rooms = [&](const std::string& extra) {
    const ProcessResult r = Openplace("segment " + (dir / "map.png").string() + " --resolution 0.05 --quiet --out " +
                                      (dir / "out").string() + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(ReadFileToString(dir / "out" / "rooms.json"))["rooms"].size();
  };
  EXPECT_EQ(rooms(" --free-thresh 0.02"), 2u);
  EXPECT_LT(rooms(""), 2u);
  const ProcessResult bad =
      Openplace("segment " + (dir / "map.png").string() +
                " --resolution 0.05 --free-thresh 0.9 --occupied-thresh 0.5 --out " + (dir / "x").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--free-thresh"), std::string::npos) << bad.err;
}

TEST(Cli, QuietWorksBeforeAndAfterTheSubcommand) {
  const fs::path dir = Scratch();
  EXPECT_TRUE(Openplace("--quiet synth --points 5000 --rooms-per-floor 4 --out " + (dir / "a").string()).out.empty());
  const ProcessResult loud = Openplace("synth --points 5000 --rooms-per-floor 4 --out " + (dir / "b").string());
  EXPECT_NE(loud.out.find("points: 5000"), std::string::npos) << loud.out;
}

TEST(Cli, SnapBuildAndEvalClassifyOnASyntheticBuilding) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 9 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code,
            0);
  const std::string scan = (dir / "b" / "scan.ply").string(), truth = (dir / "b" / "truth.json").string();
  const ProcessResult snap = Openplace("snap " + scan + " --rooms " + truth +
                                       " --views 3 --width 64 --height 48 --out " + (dir / "snap").string());
  ASSERT_EQ(snap.code, 0) << snap.err;
  EXPECT_TRUE(fs::exists(dir / "snap" / "room1_view2.png"));
  EXPECT_TRUE(fs::exists(dir / "snap" / "room1_view2_labels.png"));
  EXPECT_TRUE(fs::exists(dir / "snap" / "snapshots.json"));
  EXPECT_EQ(ReadPngGray16(dir / "snap" / "room1_view0_depth.png").height, 48);
  // Snapping again with fewer views replaces the folder: no stale third view.
  ASSERT_EQ(Openplace("snap --quiet " + scan + " --rooms " + truth + " --views 2 --width 64 --height 48 --out " +
                      (dir / "snap").string())
                .code,
            0);
  EXPECT_TRUE(fs::exists(dir / "snap" / "room1_view1.png"));
  EXPECT_FALSE(fs::exists(dir / "snap" / "room1_view2.png"));

  // Build on segmented rooms (the default), then on the truth rooms.
  const ProcessResult build = Openplace("build " + scan + " --views 4 --out " + (dir / "map").string());
  ASSERT_EQ(build.code, 0) << build.err;
  EXPECT_NE(build.out.find("encoder lexical/wordnet-3.0/"), std::string::npos) << build.out;
  const auto map = nlohmann::json::parse(ReadFileToString(dir / "map" / "map.json"));
  EXPECT_EQ(map["format"], "openplace-map");
  EXPECT_EQ(map["lookup"]["k"], 3);
  EXPECT_FALSE(map["rooms"].empty());
  EXPECT_TRUE(fs::exists(dir / "map" / "embeddings.bin"));
  EXPECT_TRUE(fs::exists(dir / "map" / map["rooms"][0]["snapshots"][0].get<std::string>()));

  ASSERT_EQ(
      Openplace("build " + scan + " --quiet --views 4 --rooms " + truth + " --out " + (dir / "tmap").string()).code, 0);
  const ProcessResult eval = Openplace("eval classify --json --map " + (dir / "tmap").string() + " --truth " + truth);
  ASSERT_EQ(eval.code, 0) << eval.err;
  const auto j = nlohmann::json::parse(eval.out);
  EXPECT_EQ(j["matched_rooms"], 6);  // the map's rooms are the truth's
  EXPECT_EQ(j["confusion"].size(), j["types"].size() + 1);
  EXPECT_GE(j["accuracy"].get<double>(), 0.0);
  // Another vocabulary is typed from the stored embeddings.
  const ProcessResult other = Openplace("eval classify --json --map " + (dir / "tmap").string() + " --truth " + truth +
                                        " --types bathroom,kitchen,bedroom");
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_EQ(nlohmann::json::parse(other.out)["types"].size(), 3u);
  // Errors: not a map, a cloud without labels is fine but says its scores are uninformative.
  const ProcessResult bad = Openplace("eval classify --map " + (dir / "b").string() + " --truth " + truth);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("map.json"), std::string::npos) << bad.err;
  const ProcessResult enc = Openplace("build " + scan + " --encoder telepathy --out " + (dir / "x").string());
  EXPECT_EQ(enc.code, 1);
  EXPECT_NE(enc.err.find("unknown encoder"), std::string::npos) << enc.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
}

TEST(Cli, ConformalOnScoreFilesKnownAnswer) {
  const fs::path dir = Scratch();
  // Ten calibration samples whose true room is the second best: ACP scores 0.9 each.
  std::string cal;
  for (int i = 0; i < 10; ++i) cal += "{\"scores\": [0.6, 0.3, 0.1], \"truth\": [1]}\n";
  testing_util::WriteBytes(dir / "cal.jsonl", cal);
  testing_util::WriteBytes(dir / "test.jsonl",
                           "{\"scores\": [0.1, 0.2, 0.7], \"truth\": [1]}\n{\"scores\": [0.5, 0.45, 0.05]}\n");
  const ProcessResult r = Openplace("conformal --calibration-scores " + (dir / "cal.jsonl").string() +
                                    " --test-scores " + (dir / "test.jsonl").string() + " --alpha 0.2");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string l1, l2, l3;
  std::getline(lines, l1);
  std::getline(lines, l2);
  std::getline(lines, l3);
  // q_hat = 0.9: keep rooms up to the first whose cumulative score exceeds it.
  // Cumulative 0.7, 0.9 (not above q_hat), 1.0 (the first above it, kept): all three.
  EXPECT_EQ(nlohmann::json::parse(l1)["set"], nlohmann::json::array({2, 1, 0}));
  // Cumulative 0.5, then 0.95 crosses q_hat and is kept: two rooms.
  EXPECT_EQ(nlohmann::json::parse(l2)["set"], nlohmann::json::array({0, 1}));
  const auto summary = nlohmann::json::parse(l3)["summary"];
  EXPECT_DOUBLE_EQ(summary["q_hat"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(summary["coverage"].get<double>(), 1.0);
  // Too few calibration samples for alpha = 0.05: the full set, said in the summary.
  const ProcessResult small =
      Openplace("conformal --calibration-scores " + (dir / "cal.jsonl").string() + " --test-scores " +
                (dir / "test.jsonl").string() + " --alpha 0.05 --method cp");
  ASSERT_EQ(small.code, 0) << small.err;
  EXPECT_NE(small.out.find("\"q_hat\":null"), std::string::npos) << small.out;
  EXPECT_NE(small.out.find("full sets"), std::string::npos);
  // Bad lines name the file and line.
  testing_util::WriteBytes(dir / "bad.jsonl",
                           "{\"scores\": [0.6, 0.3, 0.1], \"truth\": [1]}\n{\"scores\": [0.6, 0.6]}\n");
  const ProcessResult bad = Openplace("conformal --calibration-scores " + (dir / "bad.jsonl").string() +
                                      " --test-scores " + (dir / "test.jsonl").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("bad.jsonl:2"), std::string::npos) << bad.err;
}

TEST(Cli, CalibrateQueryAndEvalSelect) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  std::string maps, truths;
  for (int seed : {31, 32, 33}) {
    const fs::path b = dir / ("b" + std::to_string(seed)), m = dir / ("m" + std::to_string(seed));
    ASSERT_EQ(Openplace("synth --quiet --seed " + std::to_string(seed) + " --points 250000 --rooms-per-floor 7 --out " +
                        b.string())
                  .code,
              0);
    ASSERT_EQ(Openplace("build --quiet --no-snapshots --views 4 --rooms " + (b / "truth.json").string() + " " +
                        (b / "scan.ply").string() + " --out " + m.string())
                  .code,
              0);
    maps += " " + m.string();
    truths += " " + (b / "truth.json").string();
  }
  const std::string bank = (fs::path(OPENPLACE_SOURCE_DIR) / "data" / "instructions").string();
  const fs::path cal = dir / "calibration.json";
  const ProcessResult c =
      Openplace("calibrate --maps" + maps + " --truth" + truths + " --instructions " + bank + " --out " + cal.string());
  ASSERT_EQ(c.code, 0) << c.err;
  const auto cj = nlohmann::json::parse(ReadFileToString(cal));
  EXPECT_EQ(cj["method"], "acp");
  EXPECT_EQ(cj["coverage"], "any");
  EXPECT_EQ(cj["sets"], "tight");
  for (const char* coverage : {"any", "all"}) {
    for (const char* method : {"acp", "raps", "cp"})
      EXPECT_EQ(cj[coverage][method]["table"].size(), 99u) << coverage << method;
  }
  EXPECT_TRUE(cj["any"]["raps"].contains("raps"));
  EXPECT_GT(cj["samples"]["calibration"].get<int>(), 100);
  EXPECT_GT(cj["samples"]["skipped_no_true_room"].get<int>(), 0);  // some types are missing from small buildings
  const double alpha_star = cj["alpha_star"].get<double>();
  EXPECT_GE(alpha_star, 0.05);  // the default range: a guarantee of at least 70 %
  EXPECT_LE(alpha_star, 0.3);
  // Thresholds at the default confidence, each score with its instruction and building.
  EXPECT_DOUBLE_EQ(cj["confidence"].get<double>(), 0.9);
  EXPECT_EQ(cj["tight_sets"]["any"]["acp"]["calibration_instructions"].size(),
            cj["tight_sets"]["any"]["acp"]["calibration_scores"].size());
  EXPECT_NE(c.out.find("thresholds at 90 % confidence"), std::string::npos) << c.out;

  const std::string map = (dir / "m31").string();
  const ProcessResult q =
      Openplace("query " + map + " \"I need to use the toilet\" --json --alpha 0.2 --calibration " + cal.string());
  ASSERT_EQ(q.code, 0) << q.err;
  const auto qj = nlohmann::json::parse(q.out);
  for (const char* key : {"instruction", "method", "coverage", "alpha", "q_hat", "rooms", "all_scores"})
    EXPECT_TRUE(qj.contains(key)) << key;
  EXPECT_EQ(qj["coverage"], "any");
  EXPECT_DOUBLE_EQ(qj["alpha"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(qj["confidence"].get<double>(), 0.9);
  EXPECT_GT(qj["calibration_instructions"].get<int>(), 10);
  EXPECT_GE(qj["calibration_buildings"].get<int>(), 1);
  // Another confidence at query time: the plain quantile is lower, a surer one higher.
  const auto at = [&](const char* confidence) {
    const ProcessResult r =
        Openplace("query " + map + " \"I need to use the toilet\" --json --alpha 0.2 --confidence " + confidence +
                  " --calibration " + cal.string());
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto plain = at("0"), sure = at("0.99");
  EXPECT_DOUBLE_EQ(plain["confidence"].get<double>(), 0);
  EXPECT_DOUBLE_EQ(sure["confidence"].get<double>(), 0.99);
  ASSERT_TRUE(qj["q_hat"].is_number() && plain["q_hat"].is_number() && sure["q_hat"].is_number());
  EXPECT_LE(plain["q_hat"].get<double>(), qj["q_hat"].get<double>());
  EXPECT_GE(sure["q_hat"].get<double>(), qj["q_hat"].get<double>());
  EXPECT_NE(Openplace("query " + map + " x --confidence 0.3 --calibration " + cal.string()).code, 0);
  ASSERT_FALSE(qj["rooms"].empty());
  double total = 0;
  for (const auto& r : qj["all_scores"]) total += r["score"].get<double>();
  EXPECT_NEAR(total, 1, 1e-6);
  // How the instruction was read: a distribution over types, most likely
  // first, and the toilet is a bathroom's.
  ASSERT_FALSE(qj["instruction_types"].empty());
  double read_total = 0, previous = 2;
  for (const auto& t : qj["instruction_types"]) {
    EXPECT_LE(t["probability"].get<double>(), previous);
    previous = t["probability"].get<double>();
    read_total += previous;
  }
  EXPECT_NEAR(read_total, 1, 1e-6);
  EXPECT_EQ(qj["instruction_types"][0]["type"], "bathroom");
  // Rooms come in score order, each with a goal inside its polygon.
  const BuildingLayout layout = ReadLayout(dir / "m31" / "map.json");
  double last = 2;
  for (const auto& r : qj["rooms"]) {
    EXPECT_LE(r["score"].get<double>(), last);
    last = r["score"].get<double>();
    const RoomInfo* info = layout.FindRoom(r["id"].get<int>());
    ASSERT_NE(info, nullptr);
    EXPECT_TRUE(PointInPolygon(info->polygon, Vec2(r["goal"][0].get<double>(), r["goal"][1].get<double>())));
  }
  // Top-1 is the best-scored room; a larger alpha never gives a larger set.
  const auto top = nlohmann::json::parse(
      Openplace("query " + map + " \"I need to use the toilet\" --json --method top1 --calibration " + cal.string())
          .out);
  ASSERT_EQ(top["rooms"].size(), 1u);
  EXPECT_EQ(top["rooms"][0]["id"], qj["rooms"][0]["id"]);
  const auto wide = nlohmann::json::parse(
      Openplace("query " + map + " \"I need to use the toilet\" --json --alpha 0.05 --calibration " + cal.string())
          .out);
  EXPECT_GE(wide["rooms"].size(), qj["rooms"].size());
  // The text form says what the guarantee means.
  const ProcessResult text = Openplace("query " + map + " \"time to sleep\" --alpha 0.3 --calibration " + cal.string());
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("With probability at least 70%, this set holds a room that fits"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("read as: bedroom"), std::string::npos) << text.out;
  const ProcessResult every =
      Openplace("query " + map + " \"time to sleep\" --alpha 0.3 --coverage all --calibration " + cal.string());
  EXPECT_NE(every.out.find("holds every room that fits"), std::string::npos) << every.out;
  // RAPS and the unrestricted alpha*.
  const auto raps = nlohmann::json::parse(
      Openplace("query " + map + " \"time to sleep\" --json --method raps --calibration " + cal.string()).out);
  EXPECT_EQ(raps["method"], "raps");
  EXPECT_DOUBLE_EQ(raps["alpha"].get<double>(), cj["tight_sets"]["any"]["raps"]["alpha_star"].get<double>());
  const auto best = nlohmann::json::parse(
      Openplace("query " + map + " \"time to sleep\" --json --alpha best --calibration " + cal.string()).out);
  EXPECT_DOUBLE_EQ(best["alpha"].get<double>(), cj["tight_sets"]["any"]["acp"]["alpha_best"].get<double>());
  // Each kind of set takes its own tables: by default the file's (tight), the
  // conservative ones on request; at one alpha the tight q_hat is the smaller.
  EXPECT_EQ(qj["randomized"], false);
  EXPECT_EQ(qj["sets"], "tight");
  const auto cq = nlohmann::json::parse(
      Openplace("query " + map + " \"I need to use the toilet\" --json --alpha 0.2 --conservative --calibration " +
                cal.string())
          .out);
  EXPECT_EQ(cq["sets"], "conservative");
  EXPECT_LE(qj["q_hat"].get<double>(), cq["q_hat"].get<double>());
  EXPECT_LE(qj["rooms"].size(), cq["rooms"].size());
  EXPECT_EQ(Openplace("query " + map + " x --tight --conservative --calibration " + cal.string()).code, 2);
  EXPECT_EQ(Openplace("calibrate --maps" + maps + " --truth" + truths + " --instructions " + bank + " --out " +
                      (dir / "x.json").string() + " --sets loose")
                .code,
            2);
  EXPECT_FALSE(fs::exists(dir / "x.json"));
  const auto rq = nlohmann::json::parse(
      Openplace("query " + map + " \"time to sleep\" --json --randomized --calibration " + cal.string()).out);
  const auto& rtables = cj["randomized_sets"]["any"]["acp"];
  EXPECT_EQ(rq["randomized"], true);
  EXPECT_DOUBLE_EQ(rq["alpha"].get<double>(), rtables["alpha_star"].get<double>());
  EXPECT_DOUBLE_EQ(rq["q_hat"].get<double>(), rtables["q_hat_at_alpha_star"].get<double>());
  EXPECT_LT(rq["q_hat"].get<double>(), cj["any"]["acp"]["calibration_scores"].back().get<double>());
  EXPECT_EQ(Openplace("query " + map + " x --randomized --conservative --calibration " + cal.string()).code, 2);
  // Refusals: an empty instruction, a calibration of another encoder.
  const ProcessResult empty = Openplace("query " + map + " \"  \" --calibration " + cal.string());
  EXPECT_EQ(empty.code, 1);
  EXPECT_NE(empty.err.find("empty"), std::string::npos) << empty.err;
  auto other = cj;
  other["encoder"]["identity"] = "clip/vit-b-16/0000";
  testing_util::WriteBytes(dir / "other.json", other.dump());
  const ProcessResult wrong =
      Openplace("query " + map + " \"time to sleep\" --calibration " + (dir / "other.json").string());
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("recalibrate"), std::string::npos) << wrong.err;

  const ProcessResult e = Openplace("eval select --json --maps" + maps + " --truth" + truths + " --instructions " +
                                    bank + " --calibration " + cal.string() + " --out " + (dir / "sel").string());
  ASSERT_EQ(e.code, 0) << e.err;
  const auto ej = nlohmann::json::parse(e.out);
  EXPECT_TRUE(fs::exists(dir / "sel" / "alpha_sweep.csv"));
  EXPECT_TRUE(fs::exists(dir / "sel" / "alpha_sweep.png"));
  EXPECT_DOUBLE_EQ(ej["mean"]["top1"]["set_size"].get<double>(), 1.0);
  // pairs.jsonl: one line per pair, the scores the sets were made from; as a
  // score file of `conformal`, top-1 there covers as often as here.
  const fs::path pairs = dir / "sel" / "pairs.jsonl";
  ASSERT_EQ(ej["pairs_jsonl"], pairs.string());
  std::ifstream in(pairs);
  int lines = 0;
  for (std::string line; std::getline(in, line); ++lines) {
    const auto p = nlohmann::json::parse(line);
    const auto& scores = p["scores"];
    ASSERT_EQ(scores.size(), p["room_ids"].size());
    double total = 0;
    for (const auto& s : scores) total += s.get<double>();
    EXPECT_NEAR(total, 1, 1e-9);
    ASSERT_EQ(p["truth"].size(), p["truth_ids"].size());
    ASSERT_FALSE(p["truth"].empty());
    for (size_t k = 0; k < p["truth"].size(); ++k)
      EXPECT_EQ(p["room_ids"][p["truth"][k].get<size_t>()], p["truth_ids"][k]);
  }
  EXPECT_EQ(lines, ej["samples"].get<int>());
  const ProcessResult top1 = Openplace("conformal --method top1 --coverage any --test-scores " + pairs.string());
  ASSERT_EQ(top1.code, 0) << top1.err;
  const std::string summary = top1.out.substr(top1.out.rfind("{\"summary\""));
  EXPECT_NEAR(nlohmann::json::parse(summary)["summary"]["coverage"].get<double>(),
              ej["mean"]["top1"]["pooled_coverage"].get<double>(), 1e-12);
  // The pooled coverage with its spread over instructions.
  for (const char* at : {"mean", "mean_at_alpha_0.1"}) {
    const auto& acp = ej[at]["acp"];
    ASSERT_EQ(acp["pooled_coverage_interval"].size(), 2u) << at;
    EXPECT_LE(acp["pooled_coverage_interval"][0].get<double>(), acp["pooled_coverage"].get<double>() + 1e-12) << at;
    EXPECT_GE(acp["pooled_coverage_interval"][1].get<double>(), acp["pooled_coverage"].get<double>() - 1e-12) << at;
  }
  EXPECT_GE(ej["mean_at_alpha_0.1"]["acp"]["set_size"].get<double>(), ej["mean"]["top1"]["set_size"].get<double>());
  EXPECT_TRUE(ej["mean"].contains("raps"));
  EXPECT_EQ(ej["per_instruction"].size(), 191u);
}

TEST(Cli, UnlabelledScansAndTwoDMapsBuildAndQueryByShape) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 21 --points 300000 --rooms-per-floor 7 --out " + (dir / "b").string()).code,
            0);
  const std::string scan = (dir / "b" / "scan.ply").string();
  // An unlabelled scan: one warning line before the work, with and without --quiet, naming the fix.
  for (const std::string quiet : {"", " --quiet"}) {
    const ProcessResult b = Openplace("build --no-snapshots --views 4 --ignore-labels " + scan + " --out " +
                                      (dir / "shape").string() + quiet);
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_NE(b.err.find("no per-point labels"), std::string::npos) << b.err;
    EXPECT_NE(b.err.find("openplace model fetch openai/clip-vit-base-patch16"), std::string::npos) << b.err;
    size_t lines = 0;
    for (size_t at = b.err.find("types its rooms from their shape alone"); at != std::string::npos;
         at = b.err.find("types its rooms from their shape alone", at + 1)) {
      ++lines;
    }
    EXPECT_EQ(lines, 1u) << b.err;
  }
  const auto map = nlohmann::json::parse(ReadFileToString(dir / "shape" / "map.json"));
  EXPECT_EQ(map["typing"]["evidence"], "shape");
  for (const auto& room : map["rooms"]) {
    EXPECT_EQ(room["evidence"], nlohmann::json::array({"shape"}));
    EXPECT_FALSE(room["type"].get<std::string>().empty());
  }
  // Queries use the shape-only calibration and give non-uniform scores.
  const auto scores_spread = [](const nlohmann::json& q) {
    double lo = 1, hi = 0;
    for (const auto& r : q["all_scores"]) {
      lo = std::min(lo, r["score"].get<double>());
      hi = std::max(hi, r["score"].get<double>());
    }
    return hi - lo;
  };
  const ProcessResult q = Openplace("query " + (dir / "shape").string() + " \"I need to use the toilet\" --json");
  ASSERT_EQ(q.code, 0) << q.err;
  const auto qj = nlohmann::json::parse(q.out);
  EXPECT_NE(qj["calibration"].get<std::string>().find("lexical-shape.json"), std::string::npos);
  EXPECT_GT(scores_spread(qj), 0.05);
  EXPECT_TRUE(qj["informative"].get<bool>());
  // A map typed by shape refuses the labelled-scan calibration.
  const std::string labelled = (fs::path(OPENPLACE_SOURCE_DIR) / "data" / "calibration" / "lexical.json").string();
  const ProcessResult wrong =
      Openplace("query " + (dir / "shape").string() + " \"time to sleep\" --calibration " + labelled);
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("typed from views+shape"), std::string::npos) << wrong.err;

  // A 2D map: two 4 x 4 m rooms and a 1.2 m corridor (0.05 m per pixel).
  const Image8 img = PlanImage(200, 130,
                               {{4, 4, 84, 84},     // room A
                                {90, 4, 196, 84},   // room B
                                {4, 90, 196, 114},  // corridor
                                {40, 84, 58, 90},   // doors
                                {130, 84, 148, 90}});
  WritePng(dir / "plan.png", img);
  const ProcessResult b2 = Openplace("build " + (dir / "plan.png").string() + " --resolution 0.05 --out " +
                                     (dir / "plan").string() + " --quiet");
  ASSERT_EQ(b2.code, 0) << b2.err;
  EXPECT_NE(b2.err.find("is a 2D map"), std::string::npos) << b2.err;
  const auto pj = nlohmann::json::parse(ReadFileToString(dir / "plan" / "map.json"));
  EXPECT_EQ(pj["typing"]["evidence"], "shape");
  EXPECT_GE(pj["rooms"].size(), 2u);
  const ProcessResult q2 = Openplace("query " + (dir / "plan").string() + " \"where is the hallway\" --json");
  ASSERT_EQ(q2.code, 0) << q2.err;
  EXPECT_GT(scores_spread(nlohmann::json::parse(q2.out)), 0.01);
}

TEST(Cli, BuildAndQueryWithTheNativeClipEncoder) {
  const fs::path dir = Scratch();
  const std::string model = (fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "clip" / "hf_quickgelu").string();
  ASSERT_EQ(Openplace("synth --quiet --seed 4 --points 150000 --rooms-per-floor 5 --out " + (dir / "b").string()).code,
            0);
  const std::string scan = (dir / "b" / "scan.ply").string(), truth = (dir / "b" / "truth.json").string();
  const ProcessResult build = Openplace("build " + scan + " --quiet --views 3 --no-snapshots --rooms " + truth +
                                        " --encoder clip --model " + model + " --out " + (dir / "m").string());
  ASSERT_EQ(build.code, 0) << build.err;
  const auto map = nlohmann::json::parse(ReadFileToString(dir / "m" / "map.json"));
  EXPECT_EQ(map["encoder"]["name"], "clip");
  EXPECT_EQ(map["encoder"]["identity"].get<std::string>().rfind("clip/hf/", 0), 0u);
  EXPECT_EQ(map["encoder"]["dimension"], 16);
  const ProcessResult q = Openplace("query " + (dir / "m").string() + " \"I'm feeling hungry\" --method top1 --json");
  ASSERT_EQ(q.code, 0) << q.err;
  EXPECT_EQ(nlohmann::json::parse(q.out)["rooms"].size(), 1u);
  // A moved model folder: --model points the query at it; other weights are refused.
  fs::copy(model, dir / "moved", fs::copy_options::recursive);
  const std::string map_json = ReadFileToString(dir / "m" / "map.json");
  auto stored = nlohmann::json::parse(map_json);
  stored["encoder"]["options"]["model"] = (dir / "gone").string();
  testing_util::WriteBytes(dir / "m" / "map.json", stored.dump());
  EXPECT_EQ(Openplace("query " + (dir / "m").string() + " \"time to sleep\" --method top1").code, 1);
  const ProcessResult moved = Openplace("query " + (dir / "m").string() + " \"time to sleep\" --method top1 --model " +
                                        (dir / "moved").string());
  EXPECT_EQ(moved.code, 0) << moved.err;
  const std::string other = (fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "clip" / "openai").string();
  if (fs::exists(other)) {
    const ProcessResult wrong =
        Openplace("query " + (dir / "m").string() + " \"time to sleep\" --method top1 --model " + other);
    EXPECT_EQ(wrong.code, 1);
    EXPECT_NE(wrong.err.find("other weights"), std::string::npos) << wrong.err;
  }
  testing_util::WriteBytes(dir / "m" / "map.json", map_json);
  // ACP needs a calibration made with this encoder; the shipped one is for the lexical encoder.
  const ProcessResult acp = Openplace("query " + (dir / "m").string() + " \"I'm feeling hungry\"");
  EXPECT_EQ(acp.code, 1);
  EXPECT_NE(acp.err.find("calibration"), std::string::npos) << acp.err;
  // embed: the same vectors as the fixture's reference, normalised.
  const auto ref = nlohmann::json::parse(ReadFileToString(fs::path(model) / "reference.json"));
  const ProcessResult e = Openplace("embed --encoder clip --model " + model + " --text \"" +
                                    ref["texts"][0].get<std::string>() + "\" \"time to sleep\"");
  ASSERT_EQ(e.code, 0) << e.err;
  const auto ej = nlohmann::json::parse(e.out);
  EXPECT_EQ(ej["dimension"], 16);
  ASSERT_EQ(ej["vectors"].size(), 2u);
  const auto expected = ref["text_embeds"][0].get<std::vector<double>>();
  double norm = 0, dot = 0;
  for (size_t i = 0; i < expected.size(); ++i) norm += expected[i] * expected[i];
  for (size_t i = 0; i < expected.size(); ++i) dot += expected[i] / std::sqrt(norm) * ej["vectors"][0][i].get<double>();
  EXPECT_NEAR(dot, 1.0, 1e-4);
  const ProcessResult img =
      Openplace("embed --encoder clip --model " + model + " --image " + (fs::path(model) / "noise.png").string());
  ASSERT_EQ(img.code, 0) << img.err;
  EXPECT_EQ(nlohmann::json::parse(img.out)["vectors"].size(), 1u);
  const ProcessResult lex = Openplace("embed --text kitchen bedroom");
  if (testing_util::HaveWordNet()) {
    ASSERT_EQ(lex.code, 0) << lex.err;
    EXPECT_EQ(nlohmann::json::parse(lex.out)["encoder"].get<std::string>().rfind("lexical/", 0), 0u);
  }
  const ProcessResult missing = Openplace("build " + scan + " --encoder clip --out " + (dir / "x").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("--model"), std::string::npos) << missing.err;
}

#if OPENPLACE_HAVE_HTTPLIB
struct ServeProcess {
  pid_t pid = -1;
  int port = 0;
  int err_fd = -1;  // the rest of its stderr
  std::string err;  // what it said until it was ready
};

// Starts `openplace serve MAP --port 0` and reads its port from the line
// "openplace: serving 1 map on http://127.0.0.1:PORT/" on its stderr.
ServeProcess StartServe(const fs::path& map) {
  ServeProcess p;
  int err_pipe[2];
  if (::pipe(err_pipe) != 0) return p;
  p.pid = ::fork();
  if (p.pid == 0) {
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::close(err_pipe[0]);
    std::freopen("/dev/null", "w", stdout);
    ::execl(OPENPLACE_BINARY, OPENPLACE_BINARY, "serve", map.c_str(), "--port", "0", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(err_pipe[1]);
  p.err_fd = err_pipe[0];
  char buf[512];
  for (ssize_t n; p.port == 0 && (n = ::read(p.err_fd, buf, sizeof(buf))) > 0;) {
    p.err.append(buf, size_t(n));
    const size_t at = p.err.find("http://127.0.0.1:");
    if (at != std::string::npos && p.err.find('/', at + 17) != std::string::npos)
      p.port = std::stoi(p.err.substr(at + 17));
  }
  return p;
}

TEST(Cli, ServeAnswersWhatQueryPrintsAndStopsCleanlyOnSigterm) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  // A 2D map (built in a second): two rooms and a corridor.
  const Image8 img =
      PlanImage(160, 110, {{4, 4, 74, 64}, {80, 4, 156, 64}, {4, 70, 156, 100}, {30, 64, 48, 70}, {110, 64, 128, 70}});
  WritePng(dir / "plan.png", img);
  const fs::path map = dir / "flat";
  ASSERT_EQ(
      Openplace("build " + (dir / "plan.png").string() + " --resolution 0.05 --out " + map.string() + " --quiet").code,
      0);

  const ServeProcess server = StartServe(map);
  const pid_t pid = server.pid;
  const int port = server.port;
  std::string err = server.err;
  char buf[512];
  ASSERT_GT(port, 0) << err;
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(30, 0);
  const auto compare = [&](const std::string& body, const std::string& flags) {
    const auto served = client.Post("/maps/flat/query", body, "application/json");
    ASSERT_TRUE(served) << body;
    ASSERT_EQ(served->status, 200) << served->body;
    const ProcessResult cli = Openplace("query " + map.string() + " \"where is the hallway\" --json" + flags);
    ASSERT_EQ(cli.code, 0) << cli.err;
    EXPECT_EQ(served->body + "\n", cli.out) << body;
  };
  compare(R"({"instruction": "where is the hallway"})", "");
  compare(R"({"instruction": "where is the hallway", "method": "cp", "alpha": 0.2, "coverage": "all"})",
          " --method cp --alpha 0.2 --coverage all");
  compare(R"({"instruction": "where is the hallway", "method": "raps", "alpha": "best"})",
          " --method raps --alpha best");
  // 1,000 queries from 8 connections at once give the CLI's answers.
  {
    const std::vector<std::string> asks = {"where is the hallway", "time to sleep", "I need to use the toilet",
                                           "I'm feeling hungry"};
    std::vector<std::string> expected;
    for (const auto& ask : asks) {
      const ProcessResult cli = Openplace("query " + map.string() + " \"" + ask + "\" --json");
      ASSERT_EQ(cli.code, 0) << cli.err;
      expected.push_back(cli.out);
    }
    std::atomic<int> same{0}, different{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t) {
      threads.emplace_back([&, t] {
        httplib::Client c("127.0.0.1", port);
        c.set_read_timeout(30, 0);
        for (int i = 0; i < 125; ++i) {
          const size_t k = size_t(t + i) % asks.size();
          const auto r = c.Post("/query", nlohmann::json{{"instruction", asks[k]}}.dump(), "application/json");
          (r && r->status == 200 && r->body + "\n" == expected[k] ? same : different)++;
        }
      });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(same.load(), 1000);
    EXPECT_EQ(different.load(), 0);
  }
  const auto rooms = client.Get("/maps/flat/rooms");
  ASSERT_TRUE(rooms);
  EXPECT_EQ(nlohmann::json::parse(rooms->body)["rooms"].size(),
            nlohmann::json::parse(ReadFileToString(map / "map.json"))["rooms"].size());
  const auto overlay = client.Get("/maps/flat/floors/0/overlay.png");
  ASSERT_TRUE(overlay) << httplib::to_string(overlay.error());
  EXPECT_EQ(overlay->get_header_value("Content-Type"), "image/png");
  // SIGHUP reloads, SIGTERM drains and exits 0; the access log names method, path and status. The
  // server answers while it reloads (a new connection: under a sanitizer the reload takes seconds and
  // the idle one may have timed out).
  ::kill(pid, SIGHUP);
  ::usleep(300000);
  httplib::Client during("127.0.0.1", port);
  during.set_read_timeout(60, 0);
  const auto health = during.Get("/health");
  ASSERT_TRUE(health) << httplib::to_string(health.error());
  EXPECT_EQ(health->status, 200);
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  for (ssize_t n; (n = ::read(server.err_fd, buf, sizeof(buf))) > 0;) err.append(buf, size_t(n));
  ::close(server.err_fd);
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 0) << err;
  EXPECT_NE(err.find("POST /maps/flat/query 200"), std::string::npos) << err;
  EXPECT_NE(err.find("reloaded map flat"), std::string::npos) << err;
  // Off loopback without a token: refused before anything is bound.
  const ProcessResult open = Openplace("serve " + map.string() + " --host 0.0.0.0 --port 0");
  EXPECT_EQ(open.code, 1);
  EXPECT_NE(open.err.find("--token"), std::string::npos) << open.err;
}

// Runs headless chromium (Debian's, which make test installs) on `url`;
// `flags` are e.g. --dump-dom or --screenshot=FILE. Returns its stdout.
std::string Chromium(const std::string& flags, const std::string& url) {
  const std::string cmd =
      "timeout 90 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
      "--virtual-time-budget=8000 --window-size=1280,1400 " +
      flags + " '" + url + "' 2>/dev/null";
  std::string out;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  ::pclose(pipe);
  return out;
}

size_t Count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(Cli, TheReportAndTheLivePageShowTheRoomsAndTheSetInABrowser) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  if (std::system("command -v chromium > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no chromium (Debian: apt-get install chromium)";
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 4 --points 400000 --rooms-per-floor 7 --out " + (dir / "b").string()).code,
            0);
  const fs::path map = dir / "home";
  ASSERT_EQ(Openplace("build --quiet --views 4 " + (dir / "b" / "scan.ply").string() + " --out " + map.string()).code,
            0);
  const size_t rooms = nlohmann::json::parse(ReadFileToString(map / "map.json"))["rooms"].size();
  const std::string ask = "I need to use the toilet";
  const ProcessResult q = Openplace("query " + map.string() + " \"" + ask + "\" --json");
  ASSERT_EQ(q.code, 0) << q.err;
  const size_t set_size = nlohmann::json::parse(q.out)["set_size"].get<size_t>();
  ASSERT_GT(set_size, 0u);
  ASSERT_LT(set_size, rooms);

  const auto check_page = [&](const std::string& url, const std::string& what) {
    const std::string dom = Chromium("--dump-dom", url);
    // (The page's script holds the same markup as a template, with "${" after "room".)
    const size_t chosen = Count(dom, "<polygon class=\"room chosen\" data-room=");
    EXPECT_EQ(Count(dom, "<polygon class=\"room\" data-room=") + chosen, rooms) << what;
    EXPECT_EQ(chosen, set_size) << what;
    EXPECT_NE(dom.find("With probability at least"), std::string::npos) << what;
    const fs::path shot = dir / "shot.png";
    fs::remove(shot);
    Chromium("--screenshot=" + shot.string(), url);
    ASSERT_TRUE(fs::exists(shot)) << what;
    const Image8 img = ReadPngRgb8(shot);
    // Not blank: the plan's colours, not one background.
    std::set<uint32_t> colours;
    for (int y = 0; y < img.height; y += 4) {
      for (int x = 0; x < img.width; x += 4) {
        uint32_t c = 0;
        for (int k = 0; k < std::min(3, img.channels); ++k) c = c * 256 + img.at(x, y, k);
        colours.insert(c);
      }
    }
    EXPECT_GT(colours.size(), 20u) << what;
  };
  // The report: a file, the answers inside.
  const fs::path report = dir / "report.html";
  const ProcessResult r = Openplace("report " + map.string() + " --out " + report.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  check_page("file://" + report.string() + "?q=I%20need%20to%20use%20the%20toilet", "report");

  // The live page of the server.
  const ServeProcess server = StartServe(map);
  ASSERT_GT(server.port, 0) << server.err;
  const int port = server.port;
  const pid_t pid = server.pid;
  check_page("http://127.0.0.1:" + std::to_string(port) + "/?q=I%20need%20to%20use%20the%20toilet", "live page");
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(server.err_fd);
}

TEST(Cli, ExportedRosMapsSegmentBackIntoTheSameRooms) {
  if (!testing_util::HaveWordNet()) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  // A 2D map: three rooms and a corridor with door gaps (0.05 m per pixel).
  const Image8 img = PlanImage(220, 140,
                               {{4, 4, 74, 84},
                                {80, 4, 140, 84},
                                {146, 4, 216, 84},
                                {4, 90, 216, 134},
                                {30, 84, 48, 90},
                                {100, 84, 118, 90},
                                {170, 84, 188, 90}});
  WritePng(dir / "plan.png", img);
  const fs::path map = dir / "flat";
  ASSERT_EQ(
      Openplace("build " + (dir / "plan.png").string() + " --resolution 0.05 --out " + map.string() + " --quiet").code,
      0);
  const ProcessResult ros = Openplace("export " + map.string() + " --format ros --out " + (dir / "ros").string());
  ASSERT_EQ(ros.code, 0) << ros.err;
  for (const char* f : {"floor0.pgm", "floor0.yaml", "floor0_rooms.pgm", "rooms.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / "ros" / f)) << f;
  }
  const std::string yaml = ReadFileToString(dir / "ros" / "floor0.yaml");
  EXPECT_NE(yaml.find("resolution: 0.05"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("mode: trinary"), std::string::npos) << yaml;
  const std::string rooms_yaml = ReadFileToString(dir / "ros" / "rooms.yaml");
  EXPECT_NE(rooms_yaml.find("goal: {x: "), std::string::npos) << rooms_yaml;
  // map_server's view of it, read back by openplace: the same rooms.
  const ProcessResult seg = Openplace("segment " + (dir / "ros" / "floor0.yaml").string() + " --out " +
                                      (dir / "again").string() + " --quiet");
  ASSERT_EQ(seg.code, 0) << seg.err;
  const BuildingLayout before = ReadMap(map).layout, after = ReadLayout(dir / "again" / "rooms.json");
  ASSERT_GE(before.rooms.size(), 3u);
  EXPECT_EQ(after.rooms.size(), before.rooms.size());
  const auto matches = MatchRooms(after, before, 0.5);
  EXPECT_EQ(matches.size(), before.rooms.size());
  for (const auto& m : matches) EXPECT_GE(m.iou, 0.95) << "room " << m.truth_id;
  // GeoJSON and SVG.
  ASSERT_EQ(Openplace("export " + map.string() + " --format geojson --out " + (dir / "geo").string() + " --quiet").code,
            0);
  const auto geo = nlohmann::json::parse(ReadFileToString(dir / "geo" / "floor0.geojson"));
  EXPECT_EQ(geo["type"], "FeatureCollection");
  EXPECT_EQ(geo["features"].size(), before.rooms.size());
  EXPECT_TRUE(geo["features"][0]["properties"].contains("type_probabilities"));
  ASSERT_EQ(Openplace("export " + map.string() + " --format svg --out " + (dir / "svg").string() + " --quiet").code, 0);
  EXPECT_EQ(Count(ReadFileToString(dir / "svg" / "floor0.svg"), "<polygon"), before.rooms.size());
  // An export replaces an earlier one as a whole (nothing stale stays), and never a folder it did not write.
  EXPECT_EQ(nlohmann::json::parse(ReadFileToString(dir / "ros" / "export.json"))["files"].size(), 4u);
  ASSERT_EQ(Openplace("export " + map.string() + " --format svg --out " + (dir / "ros").string() + " --quiet").code, 0);
  EXPECT_FALSE(fs::exists(dir / "ros" / "floor0.pgm"));
  EXPECT_EQ(nlohmann::json::parse(ReadFileToString(dir / "ros" / "export.json"))["format"], "svg");
  fs::create_directories(dir / "mine");
  testing_util::WriteBytes(dir / "mine" / "notes.txt", "a user's file");
  const ProcessResult refused = Openplace("export " + map.string() + " --format ros --out " + (dir / "mine").string());
  EXPECT_EQ(refused.code, 1);
  EXPECT_TRUE(fs::exists(dir / "mine" / "notes.txt"));
  const ProcessResult bad = Openplace("export " + map.string() + " --format kml --out " + (dir / "x").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("ros, geojson or svg"), std::string::npos) << bad.err;
}

TEST(Cli, ModelFetchIntoTheCacheThenEmbedByRepoId) {
  testing_util::FakeHub hub;
  const fs::path dir = Scratch();
  const std::string env = "HF_ENDPOINT=" + hub.endpoint() + " XDG_CACHE_HOME=" + (dir / "cache").string() + " ";
  const ProcessResult fetch = Openplace("model fetch " + testing_util::kRepo, env);
  ASSERT_EQ(fetch.code, 0) << fetch.err;
  const fs::path snapshot =
      dir / "cache" / "openplace" / "models" / "tiny-org--tiny-clip" / "snapshots" / testing_util::kCommit;
  EXPECT_EQ(fetch.out, snapshot.string() + "\n");
  EXPECT_TRUE(fs::exists(snapshot / "model.safetensors"));
  // --model takes the repository id and finds the fetched snapshot; the vectors are the fixture's.
  const fs::path fixture = fs::path(OPENPLACE_SOURCE_DIR) / "tests" / "data" / "clip" / "hf_quickgelu";
  const auto ref = nlohmann::json::parse(ReadFileToString(fixture / "reference.json"));
  const std::string text = ref["texts"][0].get<std::string>();
  const ProcessResult by_id =
      Openplace("embed --encoder clip --model " + testing_util::kRepo + " --text \"" + text + "\"", env);
  const ProcessResult by_dir =
      Openplace("embed --encoder clip --model " + fixture.string() + " --text \"" + text + "\"");
  ASSERT_EQ(by_id.code, 0) << by_id.err;
  ASSERT_EQ(by_dir.code, 0) << by_dir.err;
  EXPECT_EQ(nlohmann::json::parse(by_id.out)["vectors"], nlohmann::json::parse(by_dir.out)["vectors"]);
  // An unknown repository: the hub's 404, named; a repository never fetched: how to fetch it.
  const ProcessResult missing = Openplace("model fetch tiny-org/absent --json", env);
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("404"), std::string::npos) << missing.err;
  const ProcessResult unfetched = Openplace("embed --encoder clip --model tiny-org/absent --text hi", env);
  EXPECT_EQ(unfetched.code, 1);
  EXPECT_NE(unfetched.err.find("openplace model fetch tiny-org/absent"), std::string::npos) << unfetched.err;
}
#endif

}  // namespace
}  // namespace openplace::cli
