#include "openplace/io/byte_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "openplace/util/error.h"

namespace openplace {

ByteStream::ByteStream(const std::string& path, size_t chunk_bytes) : path_(path), chunk_bytes_(chunk_bytes) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw FileError(path, "not a regular file");
  }
  file_size_ = static_cast<uint64_t>(st.st_size);
  ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  // No larger than the file: a small file costs no 4 MB buffer (Fill grows it when asked for more).
  chunk_bytes_ = size_t(std::min<uint64_t>(chunk_bytes_, std::max<uint64_t>(file_size_ + 1, 4096)));
  buffer_.resize(chunk_bytes_);
}

ByteStream::~ByteStream() {
  if (fd_ >= 0) ::close(fd_);
}

void ByteStream::Fail(const std::string& problem) const { throw FileError(path_, problem); }

size_t ByteStream::Fill(size_t n) {
  if (available() >= n) return available();
  // Move the unread tail to the front, grow when one request exceeds the buffer.
  const size_t have = available();
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, have);
    begin_ = 0;
    end_ = have;
  }
  const size_t want = std::max(n, chunk_bytes_);
  if (buffer_.size() < want) buffer_.resize(want);
  while (end_ < n || end_ < buffer_.size()) {
    const ssize_t got = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    if (got < 0) {
      if (errno == EINTR) continue;
      Fail(std::string("read error: ") + std::strerror(errno));
    }
    if (got == 0) break;
    end_ += static_cast<size_t>(got);
    file_offset_ += static_cast<uint64_t>(got);
    if (end_ >= n) break;
  }
  return available();
}

bool ByteStream::ReadLine(std::string_view& line, size_t max_len) {
  size_t scanned = 0;
  for (;;) {
    const char* start = data();
    const void* nl = std::memchr(start + scanned, '\n', available() - scanned);
    if (nl != nullptr) {
      size_t len = static_cast<const char*>(nl) - start;
      Consume(len + 1);
      if (len > 0 && start[len - 1] == '\r') --len;
      line = std::string_view(start, len);
      return true;
    }
    scanned = available();
    if (scanned > max_len) Fail("line longer than " + std::to_string(max_len) + " bytes");
    if (Fill(scanned + 1) == scanned) {  // end of file
      if (scanned == 0) return false;
      line = std::string_view(data(), scanned);
      Consume(scanned);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      return true;
    }
  }
}

std::string_view ByteStream::NextToken() {
  constexpr size_t kMaxToken = 4096;
  for (;;) {
    // Skip whitespace.
    while (available() > 0) {
      const char c = *data();
      if (c != ' ' && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v') break;
      Consume(1);
    }
    if (available() == 0 && Fill(1) == 0) return {};
    if (available() == 0) continue;
    break;
  }
  for (size_t len = 0;; ++len) {
    if (len == available()) {
      if (len > kMaxToken) Fail("token longer than " + std::to_string(kMaxToken) + " bytes");
      if (Fill(len + 1) == len) {  // token runs to end of file
        std::string_view token(data(), len);
        Consume(len);
        return token;
      }
    }
    const char c = data()[len];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
      std::string_view token(data(), len);
      Consume(len);
      return token;
    }
  }
}

}  // namespace openplace
