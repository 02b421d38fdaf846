#include "openplace/util/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "openplace/util/error.h"
#include "openplace/util/test_util.h"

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

}  // namespace
}  // namespace openplace
