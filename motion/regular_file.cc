#include "motion/regular_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl {

absl::StatusOr<RegularFileReader> RegularFileReader::Open(
    const std::string& path) {
  // O_NONBLOCK so that opening a FIFO does not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    return absl::ErrnoToStatus(err, absl::StrCat("cannot open ", path));
  }
  RegularFileReader file(fd, path, 0);  // closes fd on every return below
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    return absl::ErrnoToStatus(err, absl::StrCat("cannot stat ", path));
  }
  if (!S_ISREG(st.st_mode)) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, " is not a regular file"));
  }
  file.size_at_open_ = static_cast<uint64_t>(st.st_size);
  return file;
}

RegularFileReader::RegularFileReader(RegularFileReader&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      size_at_open_(other.size_at_open_) {}

RegularFileReader& RegularFileReader::operator=(
    RegularFileReader&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    size_at_open_ = other.size_at_open_;
  }
  return *this;
}

RegularFileReader::~RegularFileReader() {
  if (fd_ >= 0) ::close(fd_);
}

absl::StatusOr<size_t> RegularFileReader::Read(char* buffer, size_t capacity) {
  while (true) {
    const ssize_t n = ::read(fd_, buffer, capacity);
    if (n >= 0) return static_cast<size_t>(n);
    if (errno != EINTR) {
      const int err = errno;
      return absl::ErrnoToStatus(err, absl::StrCat("cannot read ", path_));
    }
  }
}

}  // namespace mugl
