#pragma once
// Outputs are written to a temporary name beside the target and renamed into
// place, so a failed or interrupted run never leaves a half-written file.
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace openplace {

class AtomicFile {
 public:
  // Opens `<path>.tmp-<pid>-<n>` for binary writing; throws FileError.
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();  // Removes the temporary file unless Commit() succeeded.
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void Write(const void* data, size_t bytes);
  void Write(std::string_view text) { Write(text.data(), text.size()); }
  // Flushes, closes and renames onto the target; throws FileError.
  void Commit();

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Writes a whole text file atomically.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

// Reads a whole file into a string; throws FileError naming the file.
std::string ReadFileToString(const std::filesystem::path& path, size_t max_bytes = size_t{1} << 30);

}  // namespace openplace
