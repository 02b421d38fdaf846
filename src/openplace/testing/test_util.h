#pragma once
// Test-only helpers (never linked into the library or the CLI): a per-test
// scratch directory, raw file writing, and checks for the library's errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <typeinfo>

#include <unistd.h>

#include "openplace/util/error.h"

namespace openplace::testing_util {

// The scratch directories of this process: one root per process, so two test
// runs at once (two build trees, a sanitizer build beside a release one) never
// write into each other's files. Removed when the process exits.
inline const std::filesystem::path& ScratchRoot() {
  struct Root {
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / "openplace_tests" / ("pid" + std::to_string(::getpid()));
    ~Root() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  };
  static const Root root;
  return root.dir;
}

// An empty directory for the current test, under ScratchRoot().
inline std::filesystem::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = ScratchRoot() / (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <typename T>
void AppendRaw(std::string& out, T value, bool big_endian = false) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

// Runs fn, expects an exception of type E whose message contains `needle`;
// any other exception, or none, fails the test.
template <typename E, typename Fn>
void ExpectErrorOfType(Fn fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected a " << typeid(E).name() << " containing '" << needle << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a " << typeid(E).name() << " containing '" << needle << "', got " << typeid(e).name()
                  << ": " << e.what();
  }
}

// A FileError (an error about one input file) whose message contains `needle`.
template <typename Fn>
void ExpectFileError(Fn fn, const std::string& needle) {
  ExpectErrorOfType<FileError>(fn, needle);
}

}  // namespace openplace::testing_util
