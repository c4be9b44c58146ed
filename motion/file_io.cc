#include "motion/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "motion/regular_file.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

// Tries before Create gives up on finding an unused temporary name.
constexpr int kMaxTempNameAttempts = 100;
// The largest single write(2); Linux transfers at most about 2 GiB a call.
constexpr size_t kMaxWriteChunk = size_t{1} << 30;

// Six random letters or digits, as mkstemp(3) uses.
std::string RandomSuffix() {
  static constexpr char kAlphabet[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  thread_local std::mt19937_64 engine = [] {
    std::random_device device;
    std::seed_seq seed{device(), device(), device(), device()};
    return std::mt19937_64(seed);
  }();
  std::uniform_int_distribution<size_t> pick(0, sizeof(kAlphabet) - 2);
  std::string suffix(6, ' ');
  for (char& c : suffix) c = kAlphabet[pick(engine)];
  return suffix;
}

// The folder holding `path`, for flushing a rename to disk.
std::string FolderOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// Best effort: a failure here loses nothing a reader could already see.
void FlushFolder(const std::string& path) {
  const int dir_fd =
      ::open(FolderOf(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) return;
  ::fsync(dir_fd);
  ::close(dir_fd);
}

}  // namespace

absl::StatusOr<std::string> ReadWholeFile(const std::string& path,
                                          uint64_t max_bytes) {
  MUGL_ASSIGN_OR_RETURN(RegularFileReader file, RegularFileReader::Open(path));
  const uint64_t size = file.size_at_open();
  if (size > max_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, " is ", size, " bytes, more than the limit of ", max_bytes));
  }
  std::string bytes(size, '\0');
  size_t done = 0;
  while (done < size) {
    MUGL_ASSIGN_OR_RETURN(size_t n,
                          file.Read(bytes.data() + done, size - done));
    if (n == 0) {
      return absl::DataLossError(
          absl::StrCat(path, " shrank while being read"));
    }
    done += n;
  }
  char extra;
  MUGL_ASSIGN_OR_RETURN(size_t grown, file.Read(&extra, 1));
  if (grown > 0) {
    return absl::AbortedError(absl::StrCat(path, " grew while being read"));
  }
  return bytes;
}

absl::StatusOr<AtomicFileWriter> AtomicFileWriter::Create(
    const std::string& path, mode_t mode) {
  for (int attempt = 0; attempt < kMaxTempNameAttempts; ++attempt) {
    std::string temp_path = absl::StrCat(path, ".tmp.", RandomSuffix());
    // O_EXCL: a name another writer holds is never shared; the kernel
    // applies the umask to `mode`.
    const int fd = ::open(temp_path.c_str(),
                          O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd >= 0) return AtomicFileWriter(fd, path, std::move(temp_path));
    const int err = errno;
    if (err != EEXIST) {
      return absl::ErrnoToStatus(
          err, absl::StrCat("cannot write ", path,
                            ": cannot create the temporary ", temp_path));
    }
  }
  return absl::AlreadyExistsError(
      absl::StrCat("cannot write ", path, ": no unused temporary name after ",
                   kMaxTempNameAttempts, " tries"));
}

AtomicFileWriter::AtomicFileWriter(AtomicFileWriter&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      temp_exists_(std::exchange(other.temp_exists_, false)),
      status_(std::move(other.status_)) {}

AtomicFileWriter& AtomicFileWriter::operator=(
    AtomicFileWriter&& other) noexcept {
  if (this != &other) {
    Discard();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    temp_path_ = std::move(other.temp_path_);
    temp_exists_ = std::exchange(other.temp_exists_, false);
    status_ = std::move(other.status_);
  }
  return *this;
}

AtomicFileWriter::~AtomicFileWriter() { Discard(); }

absl::Status AtomicFileWriter::Append(absl::string_view bytes) {
  if (!status_.ok()) return status_;
  if (fd_ < 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot write ", path_, ": already committed"));
  }
  while (!bytes.empty()) {
    const ssize_t n =
        ::write(fd_, bytes.data(), std::min(bytes.size(), kMaxWriteChunk));
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      return Fail(absl::ErrnoToStatus(
          err, absl::StrCat("cannot write the temporary ", temp_path_)));
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return absl::OkStatus();
}

absl::Status AtomicFileWriter::Commit() {
  if (!status_.ok()) return status_;
  if (fd_ < 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot write ", path_, ": already committed"));
  }
  if (::fsync(fd_) != 0) {
    const int err = errno;
    return Fail(absl::ErrnoToStatus(
        err, absl::StrCat("cannot flush the temporary ", temp_path_)));
  }
  if (::close(std::exchange(fd_, -1)) != 0) {
    const int err = errno;
    return Fail(absl::ErrnoToStatus(
        err, absl::StrCat("cannot close the temporary ", temp_path_)));
  }
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    return Fail(absl::ErrnoToStatus(
        err, absl::StrCat("cannot rename the temporary ", temp_path_)));
  }
  temp_exists_ = false;
  FlushFolder(path_);
  return absl::OkStatus();
}

void AtomicFileWriter::Discard() {
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  if (temp_exists_) {
    ::unlink(temp_path_.c_str());
    temp_exists_ = false;
  }
}

absl::Status AtomicFileWriter::Fail(const absl::Status& reason) {
  Discard();
  status_ = absl::Status(reason.code(), absl::StrCat("cannot write ", path_,
                                                     ": ", reason.message()));
  return status_;
}

absl::Status WriteFileAtomically(const std::string& path,
                                 absl::string_view bytes, mode_t mode) {
  MUGL_ASSIGN_OR_RETURN(AtomicFileWriter writer,
                        AtomicFileWriter::Create(path, mode));
  MUGL_RETURN_IF_ERROR(writer.Append(bytes));
  return writer.Commit();
}

absl::Status EnsureDirectory(const std::string& dir) {
  if (dir.empty()) return absl::OkStatus();
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    return absl::InternalError(
        absl::StrCat("cannot create directory ", dir, ": ", error.message()));
  }
  if (!std::filesystem::is_directory(dir, error)) {
    return absl::InternalError(absl::StrCat(dir, " is not a directory"));
  }
  return absl::OkStatus();
}

std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return absl::StrCat(dir, "/", name);
}

}  // namespace mugl
