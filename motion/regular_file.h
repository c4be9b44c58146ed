// Reading a regular file through one descriptor, refusing what is not one
// (directories, devices, FIFOs: a FIFO is refused without waiting for a
// writer). Used where the server reads operator-given paths (checkpoints and
// their checksums); any code may call it. A RegularFileReader is not
// synchronised: one per thread.
#ifndef MUGL_MOTION_REGULAR_FILE_H_
#define MUGL_MOTION_REGULAR_FILE_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "absl/status/statusor.h"

namespace mugl {

class RegularFileReader {
 public:
  // NotFound if `path` does not exist, InvalidArgument if it is not a
  // regular file; other failures map from errno. Every message names path.
  static absl::StatusOr<RegularFileReader> Open(const std::string& path);

  RegularFileReader(RegularFileReader&& other) noexcept;
  RegularFileReader& operator=(RegularFileReader&& other) noexcept;
  RegularFileReader(const RegularFileReader&) = delete;
  RegularFileReader& operator=(const RegularFileReader&) = delete;
  ~RegularFileReader();

  const std::string& path() const { return path_; }
  // The file's size when it was opened (it may change while it is read).
  uint64_t size_at_open() const { return size_at_open_; }

  // Reads up to `capacity` bytes into `buffer`: how many were read, 0 at the
  // end of the file. Interrupted reads are retried.
  absl::StatusOr<size_t> Read(char* buffer, size_t capacity);

 private:
  RegularFileReader(int fd, std::string path, uint64_t size)
      : fd_(fd), path_(std::move(path)), size_at_open_(size) {}

  int fd_ = -1;
  std::string path_;
  uint64_t size_at_open_ = 0;
};

}  // namespace mugl

#endif  // MUGL_MOTION_REGULAR_FILE_H_
