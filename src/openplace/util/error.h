#pragma once
// Errors raised at the library's boundaries. Expected outcomes ("no room
// found") are values, not exceptions; an Error means the caller gave something
// the library cannot use (a bad file, an option out of range).
#include <stdexcept>
#include <string>

namespace openplace {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An error about one input or output file: the message names the file.
class FileError : public Error {
 public:
  FileError(const std::string& path, const std::string& problem)
      : Error(path + ": " + problem), path_(path), problem_(problem) {}
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string path_;
  std::string problem_;
};

// Throws Error(message) when `condition` is false. For option checks.
inline void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace openplace
