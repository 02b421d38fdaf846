#pragma once
// Outputs are written to a temporary name beside the target and renamed into
// place, so a failed or interrupted run never leaves a half-written file.
#include <cstdio>
#include <filesystem>
#include <functional>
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

// Writes a whole output directory: `write` fills a new temporary directory
// beside `dir`, which then takes the place of `dir` in one step (an atomic
// exchange where the file system has one, else two renames), so that readers
// see the old output or the new one, never a mix, and nothing stale from an
// earlier run survives. An existing `dir` is replaced only when it is empty
// or holds `marker` (the file every output of this kind has, e.g.
// "rooms.json"); any other folder is refused with a FileError, so that a
// mistyped --out never deletes a user's files. On error the temporary
// directory is removed and `dir` is left as it was.
void ReplaceDirectory(const std::filesystem::path& dir, std::string_view marker,
                      const std::function<void(const std::filesystem::path& temp)>& write);

// Removes `.<name>.tmp-<pid>-<n>` and `.<name>.old-<pid>-<n>` folders in
// `parent` left by processes that no longer run (killed mid-write); called by
// ReplaceDirectory before it writes.
void RemoveStaleTemporaries(const std::filesystem::path& parent, const std::string& name);

// Reads a whole file into a string; throws FileError naming the file.
std::string ReadFileToString(const std::filesystem::path& path, size_t max_bytes = size_t{1} << 30);

}  // namespace openplace
