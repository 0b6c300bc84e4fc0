#pragma once
// Files in and out, safely: every input file is read with a stated size bound (a device such as
// /dev/zero or a pipe is refused, not read forever), and every output file is written to a
// temporary file beside it and renamed into place, so that a failing run never leaves a torn
// file or destroys the last good one (docs/robustness.md, "Readers and their bounds").
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace rfppo {

/// The bounds of rfppo's readers (docs/robustness.md): a threats file, a policy file.
constexpr std::size_t kMaxThreatsFileBytes = std::size_t{8} << 20;    ///< 10 000 threats of 800 bytes
constexpr std::size_t kMaxPolicyFileBytes = std::size_t{256} << 20;   ///< the weights: read as declared
/// JSON nesting deeper than this is refused while parsing (no rfppo document nests beyond 8).
constexpr int kMaxJsonDepth = 64;

/// Checks that `path` is a regular file of at most `max_bytes` and returns its size. Throws
/// FileNotFound when it is missing, std::invalid_argument naming the file when it is a directory,
/// a device or pipe, or too large (`what` names the kind of file: "threats file").
std::size_t checkedInputSize(const std::string& path, std::size_t max_bytes, const std::string& what);

/// The whole file, after checkedInputSize; reads at most `max_bytes` whatever the file claims.
std::string readBoundedFile(const std::string& path, std::size_t max_bytes, const std::string& what);

/// Bytes [offset, offset + count) of the file (checked by checkedInputSize first by the caller).
std::string readFileRange(const std::string& path, std::size_t offset, std::size_t count);

/// A set of output files written all or nothing: add() collects (path, contents); commit() first
/// checks every target (its folder exists, it is not a directory), writes each to a temporary
/// file beside its target (flushed to disk), and only when all are written renames them into
/// place. On any failure nothing is renamed, the temporary files are removed and
/// std::runtime_error names the file.
class OutputFiles {
 public:
  void add(std::string path, std::string contents);
  void commit();
  const std::vector<std::pair<std::string, std::string>>& files() const { return files_; }

 private:
  std::vector<std::pair<std::string, std::string>> files_;
};

/// One file written atomically (an OutputFiles of one).
void writeFileAtomically(const std::string& path, const std::string& contents);

}  // namespace rfppo
