#pragma once
// A read-only memory map of a whole file. Large read-mostly inputs (WordNet's
// data files, model weights) are mapped instead of copied, so a process pays
// only for the pages it touches and several processes share them.
#include <cstddef>
#include <filesystem>
#include <string_view>

namespace openplace {

class MappedFile {
 public:
  MappedFile() = default;
  // Throws FileError naming the file when it cannot be opened or mapped.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const char* data() const { return data_; }
  size_t size() const { return size_; }
  std::string_view view() const { return {data_, size_}; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void Release();
  std::filesystem::path path_;
  const char* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace openplace
