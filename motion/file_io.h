// Reading a whole file and replacing a whole file atomically: the one place
// the project does either (checkpoints, exports, .npy/.npz, training data,
// token and certificate files). Also creating an output folder and joining
// a folder and a file name.
//
// Any code may call these (POSIX only: no LibTorch, gRPC or HDF5). The free
// functions are thread-safe. An AtomicFileWriter is not synchronised: one
// thread at a time uses it. Writers of the same path, in threads or
// processes, never interleave: each stages its own temporary file and the
// last rename wins with a whole file.
#ifndef MUGL_MOTION_FILE_IO_H_
#define MUGL_MOTION_FILE_IO_H_

#include <sys/types.h>

#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// For ReadWholeFile callers that accept a file of any size.
inline constexpr uint64_t kNoFileSizeLimit =
    std::numeric_limits<uint64_t>::max();

// The permissions a new file gets before the umask, as open(2) and
// std::ofstream create files.
inline constexpr mode_t kDefaultNewFileMode = 0666;

// The bytes of the regular file at `path`, exactly as long as it was when it
// was opened (through RegularFileReader). NotFound if it does not exist;
// InvalidArgument if it is not a regular file (a FIFO is refused without
// waiting for a writer) or is larger than `max_bytes` ("<path> is N bytes,
// more than the limit of M", checked before reading); DataLoss if it shrank
// and Aborted if it grew while being read; other failures map from errno.
// Every message names `path`.
absl::StatusOr<std::string> ReadWholeFile(const std::string& path,
                                          uint64_t max_bytes);

// Replaces the file at `path` with new content so that a reader sees either
// the old file or the whole new one, never a part, even after a crash:
//
//   absl::StatusOr<AtomicFileWriter> writer = AtomicFileWriter::Create(path);
//   if (!writer.ok()) return writer.status();
//   MUGL_RETURN_IF_ERROR(writer->Append(header));
//   MUGL_RETURN_IF_ERROR(writer->Append(body));
//   return writer->Commit();
//
// The content is staged in a new temporary file "<path>.tmp.XXXXXX" in the
// same folder; Commit flushes it to disk, renames it over `path` and flushes
// the folder. A writer destroyed without a successful Commit removes its
// temporary and leaves `path` as it was. Errors map from errno (NotFound if
// the folder does not exist, PermissionDenied, ...); every message names
// `path` and says which step failed and why.
class AtomicFileWriter {
 public:
  // Creates the empty temporary with permissions `mode` less the umask (as
  // open(2) would create `path` itself).
  static absl::StatusOr<AtomicFileWriter> Create(
      const std::string& path, mode_t mode = kDefaultNewFileMode);

  AtomicFileWriter(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter& operator=(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  // The file that Commit replaces.
  const std::string& path() const { return path_; }
  // The staged file. Append writes to it; a library that can only write to
  // a path (libhdf5) may instead write there itself and must have closed
  // the file before Commit.
  const std::string& temp_path() const { return temp_path_; }

  // Writes all of `bytes` at the end of the staged file (interrupted and
  // short writes are retried). After a failure every later call fails.
  absl::Status Append(absl::string_view bytes);

  // Flushes the staged file to disk, closes it, renames it over `path` and
  // flushes the folder (that last flush is best effort: the file is in place
  // once the rename succeeded). On failure the temporary is removed and
  // `path` is untouched. Call once.
  absl::Status Commit();

 private:
  AtomicFileWriter(int fd, std::string path, std::string temp_path)
      : fd_(fd),
        path_(std::move(path)),
        temp_path_(std::move(temp_path)),
        temp_exists_(true) {}

  // Closes the descriptor and removes the temporary, if still there.
  void Discard();
  // Discards, then remembers and returns `reason` with its message after
  // "cannot write <path>: ".
  absl::Status Fail(const absl::Status& reason);

  int fd_ = -1;  // -1 once closed
  std::string path_;
  std::string temp_path_;
  bool temp_exists_ = false;  // false once renamed over path_ or removed
  absl::Status status_;       // the first failure; later calls return it
};

// Replaces the file at `path` with `bytes` through an AtomicFileWriter.
absl::Status WriteFileAtomically(const std::string& path,
                                 absl::string_view bytes,
                                 mode_t mode = kDefaultNewFileMode);

// Creates `dir` and its missing parents. Internal (with the reason) if it
// cannot, or if `dir` exists and is not a directory. An empty `dir` means the
// current directory and is accepted.
absl::Status EnsureDirectory(const std::string& dir);

// `dir` + "/" + `name` (just `name` if `dir` is empty; no doubled slash).
std::string JoinPath(const std::string& dir, const std::string& name);

}  // namespace mugl

#endif  // MUGL_MOTION_FILE_IO_H_
