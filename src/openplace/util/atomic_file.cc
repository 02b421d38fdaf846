#include "openplace/util/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "openplace/util/error.h"

namespace openplace {
namespace {
std::string ErrnoText() { return std::strerror(errno); }
}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  static std::atomic<int> counter{0};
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
