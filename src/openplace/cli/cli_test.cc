// End-to-end tests of the openplace binary: exit codes, messages, outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "openplace/cli/commands.h"
#include "openplace/io/layout.h"
#include "openplace/util/test_util.h"
#include "openplace/io/read.h"
#include "openplace/io/png.h"
#include "openplace/util/atomic_file.h"
#include "openplace/segment/segment.h"

#include <nlohmann/json.hpp>

namespace openplace::cli {
namespace {
namespace fs = std::filesystem;

struct ProcessResult {
  int code = -1;
  std::string out, err;
};

ProcessResult Openplace(const std::string& args) {
  const fs::path err_file = fs::temp_directory_path() / ("openplace_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(OPENPLACE_BINARY) + " " + args + " 2>" + err_file.string() + " </dev/null";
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

TEST(Cli, HelpListsTheSubcommands) {
  const ProcessResult r = Openplace("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* sub : {"synth", "info", "demo"}) EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
  EXPECT_EQ(Openplace("synth --help").code, 0);
  EXPECT_NE(Openplace("").code, 0);  // a subcommand is required
}

TEST(Cli, SynthThenInfoRoundTrip) {
  const fs::path dir = Scratch();
  const ProcessResult synth = Openplace("synth --seed 2 --points 20000 --rooms-per-floor 6 --out " + (dir / "b").string() + " --quiet");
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
  const ProcessResult bad = Openplace("synth --layout " + (dir / "bad.json").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("polygon"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "o" / "scan.ply")) << "nothing is written on error";

  EXPECT_NE(Openplace("synth --out x --points 10 --density 5").code, 0);  // mutually exclusive
  EXPECT_NE(Openplace("synth --out x --floors 9").code, 0);
}

TEST(Cli, SegmentThenEvalOnASyntheticBuilding) {
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 5 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code, 0);
  const ProcessResult seg = Openplace("segment " + (dir / "b" / "scan.ply").string() + " --out " + (dir / "s").string());
  ASSERT_EQ(seg.code, 0) << seg.err;
  EXPECT_NE(seg.out.find("rooms:"), std::string::npos);
  for (const char* f : {"rooms.json", "floor0_rooms.png", "floor0_overlay.png", "floor0_border.png"}) {
    EXPECT_TRUE(fs::exists(dir / "s" / f)) << f;
  }
  const ProcessResult eval = Openplace("eval segment --json --pred " + (dir / "s" / "rooms.json").string() + " --truth " +
                                       (dir / "b" / "truth.json").string());
  ASSERT_EQ(eval.code, 0) << eval.err;
  const auto j = nlohmann::json::parse(eval.out);
  EXPECT_GE(j["overall"]["miou"].get<double>(), 0.5);
  EXPECT_EQ(j["overall"]["truth"].get<int>(), 6);
  // The command uses the library's defaults: same rooms as SegmentPointCloud with SegmentOptions{}.
  const Segmentation direct = SegmentPointCloud(ReadPointCloud(dir / "b" / "scan.ply"), SegmentOptions{});
  EXPECT_EQ(ReadLayout(dir / "s" / "rooms.json").rooms.size(), direct.layout.rooms.size());
  EXPECT_EQ(j["overall"]["predicted"].get<int>(), static_cast<int>(direct.layout.rooms.size()));
  // Bad input: a missing file and an absurd cell size are one-line errors.
  EXPECT_EQ(Openplace("segment " + (dir / "none.ply").string() + " --out " + (dir / "x").string()).code, 1);
  const ProcessResult cell = Openplace("segment " + (dir / "b" / "scan.ply").string() + " --cell-size 0 --out " + (dir / "y").string());
  EXPECT_EQ(cell.code, 1);
  EXPECT_NE(cell.err.find("cell size"), std::string::npos) << cell.err;
  EXPECT_FALSE(fs::exists(dir / "y" / "rooms.json"));
}

TEST(Cli, QuietWorksBeforeAndAfterTheSubcommand) {
  const fs::path dir = Scratch();
  EXPECT_TRUE(Openplace("--quiet synth --points 5000 --rooms-per-floor 4 --out " + (dir / "a").string()).out.empty());
  const ProcessResult loud = Openplace("synth --points 5000 --rooms-per-floor 4 --out " + (dir / "b").string());
  EXPECT_NE(loud.out.find("points: 5000"), std::string::npos) << loud.out;
}

TEST(Cli, SnapBuildAndEvalClassifyOnASyntheticBuilding) {
  if (!fs::exists("/usr/share/wordnet/data.noun") && !std::getenv("OPENPLACE_WORDNET_DIR")) GTEST_SKIP() << "no WordNet";
  const fs::path dir = Scratch();
  ASSERT_EQ(Openplace("synth --quiet --seed 9 --points 300000 --rooms-per-floor 6 --out " + (dir / "b").string()).code, 0);
  const std::string scan = (dir / "b" / "scan.ply").string(), truth = (dir / "b" / "truth.json").string();
  const ProcessResult snap =
      Openplace("snap " + scan + " --rooms " + truth + " --views 3 --width 64 --height 48 --out " + (dir / "snap").string());
  ASSERT_EQ(snap.code, 0) << snap.err;
  EXPECT_TRUE(fs::exists(dir / "snap" / "room1_view2.png"));
  EXPECT_TRUE(fs::exists(dir / "snap" / "room1_view2_labels.png"));
  EXPECT_TRUE(fs::exists(dir / "snap" / "snapshots.json"));
  EXPECT_EQ(ReadPngGray16(dir / "snap" / "room1_view0_depth.png").height, 48);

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

  ASSERT_EQ(Openplace("build " + scan + " --quiet --views 4 --rooms " + truth + " --out " + (dir / "tmap").string()).code, 0);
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

}  // namespace
}  // namespace openplace::cli
