#include "tests/server/test_checkpoints.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "model/checkpoint.h"
#include "model/importer.h"
#include "model/random_checkpoint.h"
#include "tests/common/shared_data.h"

namespace mugl::testing {
namespace {

std::string CacheDir() {
#ifdef MUGL_BINARY_DIR
  const std::string dir = absl::StrCat(MUGL_BINARY_DIR, "/test-checkpoints");
#else
  const std::string dir = "/tmp/mugl-test-checkpoints";
#endif
  ::mkdir(dir.c_str(), 0755);
  return dir;
}

bool Exists(const std::string& path) {
  struct stat info;
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

// Writes `checkpoint` to a file of this process, then renames it to `path`.
absl::Status WriteAtomically(const std::string& path,
                             const Checkpoint& checkpoint) {
  const std::string mine = absl::StrCat(path, ".", ::getpid(), ".part");
  if (absl::Status s = WriteCheckpoint(mine, checkpoint); !s.ok()) return s;
  if (std::rename(mine.c_str(), path.c_str()) != 0) {
    std::remove(mine.c_str());
    return absl::InternalError(absl::StrCat("cannot rename to ", path));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::string> RandomCheckpointFile(const std::string& version,
                                                 uint64_t seed) {
  const std::string path =
      absl::StrCat(CacheDir(), "/random-", version, "-", seed, ".mugl");
  if (Exists(path) && InspectCheckpoint(path).ok()) return path;
  absl::StatusOr<Checkpoint> checkpoint =
      MakeRandomCheckpoint(SyntheticManifest(version), seed);
  if (!checkpoint.ok()) return checkpoint.status();
  if (absl::Status s = WriteAtomically(path, *checkpoint); !s.ok()) return s;
  return path;
}

absl::StatusOr<std::string> PublishedCheckpointFile() {
  if (!HaveSharedFile("model_199.pt")) {
    return absl::NotFoundError("the published release is absent");
  }
  const std::string path = absl::StrCat(CacheDir(), "/published-199.mugl");
  if (Exists(path) && InspectCheckpoint(path).ok()) return path;
  absl::StatusOr<Checkpoint> checkpoint =
      ImportPublished(SourcesInDirectory(SharedDir()));
  if (!checkpoint.ok()) return checkpoint.status();
  if (absl::Status s = WriteAtomically(path, *checkpoint); !s.ok()) return s;
  return path;
}

std::string MakeTempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = absl::StrCat(base != nullptr && *base ? base : "/tmp",
                                     "/mugl-test-XXXXXX");
  if (::mkdtemp(pattern.data()) == nullptr) return "/tmp";
  return pattern;
}

absl::Status DropInVersion(const std::string& root, const std::string& model,
                           int64_t version, const std::string& checkpoint) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path staging = fs::path(root) / model / ".incoming";
  fs::create_directories(staging, error);
  if (!error) {
    fs::copy_file(checkpoint, staging / "model.mugl",
                  fs::copy_options::overwrite_existing, error);
  }
  if (!error) {
    fs::rename(staging, fs::path(root) / model / absl::StrCat(version), error);
  }
  if (error) {
    return absl::InternalError(absl::StrCat("cannot drop in version ", version,
                                            " of ", model, ": ",
                                            error.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

absl::Status WriteFileBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

}  // namespace mugl::testing
