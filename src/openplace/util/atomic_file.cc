#include "openplace/util/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "openplace/util/error.h"

namespace openplace {
namespace {
std::string ErrnoText() { return std::strerror(errno); }

// Removes the entries of `parent` named `<prefix><pid>-<n>` whose process no
// longer runs.
void RemoveEntriesOfDeadProcesses(const std::filesystem::path& parent, const std::string& prefix) {
  namespace fs = std::filesystem;
  std::error_code error;
  for (fs::directory_iterator it(parent, error), end; !error && it != end; it.increment(error)) {
    const std::string file = it->path().filename().string();
    if (file.rfind(prefix, 0) != 0) continue;
    // "<prefix><pid>-<n>": stale when that process is gone.
    const std::string rest = file.substr(prefix.size());
    const size_t dash = rest.find('-');
    if (dash == std::string::npos || dash == 0) continue;
    long pid = 0;
    try {
      pid = std::stol(rest.substr(0, dash));
    } catch (const std::exception&) {
      continue;
    }
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  static std::atomic<int> counter{0};
  // Temporaries of this file left by killed runs go first.
  const std::filesystem::path parent = path_.has_parent_path() ? path_.parent_path() : std::filesystem::path(".");
  RemoveEntriesOfDeadProcesses(parent, path_.filename().string() + ".tmp-");
  temp_path_ = path_;
  temp_path_ += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  file_ = std::fopen(temp_path_.c_str(), "wb");
  if (file_ == nullptr) throw FileError(path_.string(), "cannot open for writing: " + ErrnoText());
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
}

void AtomicFile::Write(const void* data, size_t bytes) {
  if (bytes == 0) return;
  if (file_ == nullptr || std::fwrite(data, 1, bytes, file_) != bytes) {
    throw FileError(path_.string(), "write failed: " + ErrnoText());
  }
}

void AtomicFile::Commit() {
  if (file_ == nullptr) throw FileError(path_.string(), "already committed");
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed) throw FileError(path_.string(), "write failed: " + ErrnoText());
  std::error_code error;
  std::filesystem::rename(temp_path_, path_, error);
  if (error) throw FileError(path_.string(), "cannot rename into place: " + error.message());
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicFile file(path);
  file.Write(contents);
  file.Commit();
}

void RemoveStaleTemporaries(const std::filesystem::path& parent, const std::string& name) {
  for (const char* kind : {".tmp-", ".old-"}) RemoveEntriesOfDeadProcesses(parent, "." + name + kind);
}

void ReplaceDirectory(const std::filesystem::path& dir, std::string_view marker,
                      const std::function<void(const std::filesystem::path& temp)>& write) {
  namespace fs = std::filesystem;
  static std::atomic<int> counter{0};
  const fs::path target = fs::absolute(dir).lexically_normal();
  const fs::path parent = target.parent_path();
  const std::string name = target.filename().string();
  Require(!name.empty() && name != "." && name != "..", "output folder has no name: " + dir.string());
  std::error_code error;
  const bool had_old = fs::exists(target, error);
  if (had_old) {
    if (!fs::is_directory(target, error)) throw FileError(target.string(), "exists and is not a folder");
    const bool empty = fs::is_empty(target, error);
    if (!empty && !fs::exists(target / marker, error)) {
      throw FileError(target.string(), "exists and is not an earlier output (it has no " + std::string(marker) +
                                           "); choose a new folder or empty this one");
    }
  }
  fs::create_directories(parent, error);
  if (error) throw FileError(parent.string(), "cannot create folder: " + error.message());
  RemoveStaleTemporaries(parent, name);
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path temp = parent / ("." + name + ".tmp-" + tag);
  fs::remove_all(temp, error);
  fs::create_directory(temp, error);
  if (error) throw FileError(temp.string(), "cannot create folder: " + error.message());
  try {
    write(temp);
    if (!had_old) {
      fs::rename(temp, target, error);
      if (error) throw FileError(target.string(), "cannot move the new output into place: " + error.message());
      return;
    }
    // Linux: swap the two folders atomically, then remove the old one.
    if (::renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(temp, error);
      return;
    }
    // A file system without exchange: move the old one aside first.
    const fs::path old = parent / ("." + name + ".old-" + tag);
    fs::rename(target, old, error);
    if (error) throw FileError(target.string(), "cannot replace the existing output: " + error.message());
    fs::rename(temp, target, error);
    if (error) {
      std::error_code ignored;
      fs::rename(old, target, ignored);
      throw FileError(target.string(), "cannot move the new output into place: " + error.message());
    }
    fs::remove_all(old, error);
  } catch (...) {
    fs::remove_all(temp, error);
    throw;
  }
}

std::string ReadFileToString(const std::filesystem::path& path, size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path.string(), "cannot open for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw FileError(path.string(), "cannot determine file size");
  if (static_cast<uint64_t>(size) > max_bytes) {
    throw FileError(path.string(), "file too large (" + std::to_string(size) + " bytes)");
  }
  std::string contents(static_cast<size_t>(size), '\0');
  in.seekg(0);
  in.read(contents.data(), size);
  if (!in) throw FileError(path.string(), "read failed");
  return contents;
}

}  // namespace openplace
