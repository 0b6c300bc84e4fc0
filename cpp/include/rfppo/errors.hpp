#pragma once
// Exception types of rfppo. Bad input throws std::invalid_argument (Python: ValueError) and
// names the offending value; a missing file throws FileNotFound (Python: FileNotFoundError).
#include <stdexcept>
#include <string>

namespace rfppo {

class FileNotFound : public std::runtime_error {
 public:
  explicit FileNotFound(const std::string& path)
      : std::runtime_error("file not found: '" + path + "'"), path_(path) {}
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace rfppo
