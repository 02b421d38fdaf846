#pragma once
// Buffered sequential reading of a file in fixed-size chunks. The readers
// decode straight out of this buffer, so the file is never held in memory
// whole: peak memory stays at the decoded points plus one chunk.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace openplace {

class ByteStream {
 public:
  // Throws FileError when the file cannot be opened.
  explicit ByteStream(const std::string& path, size_t chunk_bytes = size_t{4} << 20);
  ~ByteStream();
  ByteStream(const ByteStream&) = delete;
  ByteStream& operator=(const ByteStream&) = delete;

  // Makes at least `n` bytes available at data() unless the file ends first;
  // returns the number available. `n` may exceed the chunk size.
  size_t Fill(size_t n);
  const char* data() const { return buffer_.data() + begin_; }
  size_t available() const { return end_ - begin_; }
  void Consume(size_t n) { begin_ += n; }
  // Bytes of the file not consumed yet (buffered or still on disk).
  uint64_t remaining() const { return file_size_ - consumed_offset(); }
  uint64_t consumed_offset() const { return file_offset_ - (end_ - begin_); }
  uint64_t file_size() const { return file_size_; }
  const std::string& path() const { return path_; }

  // Throws FileError(path, problem).
  [[noreturn]] void Fail(const std::string& problem) const;

  // Reads a '\n'-terminated line (without the terminator, '\r' stripped);
  // false at end of file. Lines longer than max_len fail.
  bool ReadLine(std::string_view& line, size_t max_len = 1 << 16);
  // Skips ASCII whitespace and returns the next token; empty at end of file.
  std::string_view NextToken();

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t file_size_ = 0;
  uint64_t file_offset_ = 0;  // bytes read from the file into the buffer so far
  size_t chunk_bytes_;
  std::vector<char> buffer_;
  size_t begin_ = 0, end_ = 0;
};

}  // namespace openplace
