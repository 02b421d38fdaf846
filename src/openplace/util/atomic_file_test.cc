#include "openplace/util/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "openplace/testing/test_util.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {
namespace fs = std::filesystem;

fs::path TempDir() { return testing_util::ScratchDir(); }

TEST(AtomicFile, CommitRenamesAndContentRoundTrips) {
  const fs::path dir = TempDir();
  WriteFileAtomically(dir / "a.txt", "hello");
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "hello");
  // Only the target remains: no temporary files.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, AbandonedWriteLeavesNothingAndKeepsOldFile) {
  const fs::path dir = TempDir();
  WriteFileAtomically(dir / "a.txt", "old");
  {
    AtomicFile file(dir / "a.txt");
    file.Write("new but abandoned");
  }
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

// The pid of a process that has exited (and been reaped): what a killed run leaves in its temporaries' names.
long DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  return long(child);
}

TEST(AtomicFile, TemporariesOfKilledRunsAreRemovedByTheNextWrite) {
  const fs::path dir = TempDir();
  const std::string dead = std::to_string(DeadPid()), alive = std::to_string(long(::getppid()));
  for (const std::string& name :
       {"a.txt.tmp-" + dead + "-0", "a.txt.tmp-" + alive + "-3", "b.txt.tmp-" + dead + "-1"}) {
    testing_util::WriteBytes(dir / name, "left by a run");
  }
  fs::create_directories(dir / (".map.tmp-" + dead + "-2"));
  fs::create_directories(dir / (".map.old-" + dead + "-0"));
  fs::create_directories(dir / (".map.tmp-" + alive + "-0"));
  WriteFileAtomically(dir / "a.txt", "new");
  EXPECT_FALSE(fs::exists(dir / ("a.txt.tmp-" + dead + "-0")));  // its process is gone
  EXPECT_TRUE(fs::exists(dir / ("a.txt.tmp-" + alive + "-3")));  // still running: maybe writing now
  EXPECT_TRUE(fs::exists(dir / ("b.txt.tmp-" + dead + "-1")));   // another file's: its own write removes it
  RemoveStaleTemporaries(dir, "map");
  EXPECT_FALSE(fs::exists(dir / (".map.tmp-" + dead + "-2")));
  EXPECT_FALSE(fs::exists(dir / (".map.old-" + dead + "-0")));
  EXPECT_TRUE(fs::exists(dir / (".map.tmp-" + alive + "-0")));
}

TEST(AtomicFile, MissingDirectoryAndMissingFileNameThePath) {
  const fs::path dir = TempDir();
  try {
    AtomicFile file(dir / "no" / "such" / "dir.txt");
    FAIL();
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("dir.txt"), std::string::npos);
  }
  EXPECT_THROW(ReadFileToString(dir / "missing.bin"), FileError);
}

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ReplaceDirectory, NewOutputReplacesTheOldWholeAndFailuresLeaveItAsItWas) {
  const fs::path root = TempDir() / "replace";
  fs::create_directories(root);
  const fs::path out = root / "out";
  auto write = [](std::vector<std::string> files) {
    return [files](const fs::path& temp) {
      for (const auto& f : files) WriteFileAtomically(temp / f, f);
    };
  };
  ReplaceDirectory(out, "rooms.json", write({"rooms.json", "floor0_overlay.png", "floor1_overlay.png"}));
  EXPECT_EQ(Names(out), (std::vector<std::string>{"floor0_overlay.png", "floor1_overlay.png", "rooms.json"}));
  // A rerun with one floor leaves no stale floor1 picture.
  ReplaceDirectory(out, "rooms.json", write({"rooms.json", "floor0_overlay.png"}));
  EXPECT_EQ(Names(out), (std::vector<std::string>{"floor0_overlay.png", "rooms.json"}));
  // A failing writer: the old output stays, no temporary folder remains.
  EXPECT_THROW(ReplaceDirectory(out, "rooms.json",
                                [](const fs::path& temp) {
                                  WriteFileAtomically(temp / "rooms.json", "half");
                                  throw Error("disk full");
                                }),
               Error);
  EXPECT_EQ(ReadFileToString(out / "rooms.json"), "rooms.json");
  EXPECT_EQ(Names(root), (std::vector<std::string>{"out"}));
  // A folder that is not an earlier output is refused, whatever it holds.
  const fs::path home = root / "home";
  fs::create_directories(home);
  WriteFileAtomically(home / "thesis.tex", "years of work");
  testing_util::ExpectFileError([&] { ReplaceDirectory(home, "rooms.json", write({"rooms.json"})); },
                                "not an earlier output");
  EXPECT_EQ(Names(home), (std::vector<std::string>{"thesis.tex"}));
  // An empty folder and a new one are fine.
  fs::create_directories(root / "empty");
  ReplaceDirectory(root / "empty", "rooms.json", write({"rooms.json"}));
  ReplaceDirectory(root / "new" / "deeper", "rooms.json", write({"rooms.json"}));
  EXPECT_EQ(Names(root / "new" / "deeper"), (std::vector<std::string>{"rooms.json"}));
  // Debris of a killed run (a process id that no longer exists) is removed by
  // the next run; a live process's temporary folder is left alone.
  const fs::path debris = root / ".out.tmp-2147480000-0",
                 live = root / (".out.tmp-" + std::to_string(::getppid()) + "-0");
  fs::create_directories(debris / "snapshots");
  fs::create_directories(live);
  ReplaceDirectory(out, "rooms.json", write({"rooms.json"}));
  EXPECT_FALSE(fs::exists(debris));
  EXPECT_TRUE(fs::exists(live));
  fs::remove_all(live);
  // A file in the way is refused.
  WriteFileAtomically(root / "file", "x");
  testing_util::ExpectFileError([&] { ReplaceDirectory(root / "file", "rooms.json", write({"rooms.json"})); },
                                "not a folder");
}

}  // namespace
}  // namespace openplace
