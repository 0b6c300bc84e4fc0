#include "rfppo/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include "rfppo/errors.hpp"

namespace rfppo {

namespace fs = std::filesystem;

namespace {

std::string megabytes(std::size_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1048576.0);
  return text;
}

/// A temporary name beside `target`: hidden, unique per process and call.
std::string temporaryName(const std::string& target) {
  static std::mt19937_64 names{std::random_device{}()};
  const fs::path p(target);
  char tag[40];
  std::snprintf(tag, sizeof tag, ".tmp.%d.%016llx", static_cast<int>(::getpid()),
                static_cast<unsigned long long>(names()));
  return (p.parent_path() / ("." + p.filename().string() + tag)).string();
}

void writeAndSync(const std::string& path, const std::string& contents) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot write '" + path + "': " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
}

}  // namespace

std::size_t checkedInputSize(const std::string& path, std::size_t max_bytes, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw FileNotFound(path);
    throw std::invalid_argument("cannot read the " + what + " '" + path + "': " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw std::invalid_argument("the " + what + " '" + path + "' is a directory");
  if (!S_ISREG(st.st_mode))
    throw std::invalid_argument("the " + what + " '" + path + "' is not a regular file (a device or a pipe?)");
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size > max_bytes)
    throw std::invalid_argument("the " + what + " '" + path + "' is " + megabytes(size) + ", more than the " +
                                megabytes(max_bytes) + " such a file may be");
  return size;
}

std::string readFileRange(const std::string& path, std::size_t offset, std::size_t count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileNotFound(path);
  std::string out(count, '\0');
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(out.data(), static_cast<std::streamsize>(count));
  if (static_cast<std::size_t>(in.gcount()) != count)
    throw std::invalid_argument("'" + path + "' ended early (it changed while it was read?)");
  return out;
}

std::string readBoundedFile(const std::string& path, std::size_t max_bytes, const std::string& what) {
  const std::size_t size = checkedInputSize(path, max_bytes, what);
  return readFileRange(path, 0, size);
}

void OutputFiles::add(std::string path, std::string contents) {
  files_.emplace_back(std::move(path), std::move(contents));
}

void OutputFiles::commit() {
  for (const auto& [path, contents] : files_) {
    std::error_code ec;
    const fs::path target(path);
    if (fs::is_directory(target, ec)) throw std::runtime_error("cannot write '" + path + "': it is a directory");
    const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (!fs::is_directory(folder, ec))
      throw std::runtime_error("cannot write '" + path + "': the folder '" + folder.string() + "' does not exist");
  }
  std::vector<std::string> temporaries;
  auto discard = [&] {
    for (const std::string& t : temporaries) std::remove(t.c_str());
  };
  try {
    for (const auto& [path, contents] : files_) {
      temporaries.push_back(temporaryName(path));
      writeAndSync(temporaries.back(), contents);
    }
  } catch (...) {
    discard();  // (a unique name: the one that failed is ours too, if it was created at all)
    throw;
  }
  for (std::size_t k = 0; k < files_.size(); ++k)
    if (std::rename(temporaries[k].c_str(), files_[k].first.c_str()) != 0) {
      const int err = errno;
      for (std::size_t j = k; j < temporaries.size(); ++j) std::remove(temporaries[j].c_str());
      throw std::runtime_error("cannot move the written file into '" + files_[k].first + "': " + std::strerror(err));
    }
}

void writeFileAtomically(const std::string& path, const std::string& contents) {
  OutputFiles one;
  one.add(path, contents);
  one.commit();
}

}  // namespace rfppo
