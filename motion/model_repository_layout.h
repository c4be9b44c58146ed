// The on-disk layout of a model repository, as mugl-server --model_repository
// reads it and mugl-train --repository and ModelAdmin.LoadCheckpoint write it:
//
//   DIR/<model>/<version>/<name>.mugl   one native checkpoint per version
//   DIR/<model>/labels                  optional: "<label> <version>" lines
//
// Model names are 1 to 128 characters of [A-Za-z0-9._-] not starting with a
// dot; versions are decimal integers 1 .. 2^63 - 1 (the directory name, as in
// TF Serving). Anything else in DIR or DIR/<model> (dot files, the staging
// directories below, READMEs) is ignored. A version is added atomically: it is
// written into a staging directory DIR/<model>/.staging-XXXXXX and then
// renamed to DIR/<model>/<version>, so a reader sees a whole version or none.
//
// Who may call it: the server's repository watcher, the admin service, the
// trainer and tests. POSIX file-system calls only (no LibTorch): the free
// functions are thread-safe; concurrent writers of one model each get their
// own version number (a rename onto an existing version fails and the next
// number is tried).
#ifndef MUGL_MOTION_MODEL_REPOSITORY_LAYOUT_H_
#define MUGL_MOTION_MODEL_REPOSITORY_LAYOUT_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

inline constexpr char kLabelsFileName[] = "labels";
inline constexpr char kStableLabel[] = "stable";
inline constexpr int kMaxModelNameBytes = 128;

// Identifies one state of a file: a version whose checkpoint is rewritten
// (or finished being copied) has another fingerprint, and is tried again.
struct FileFingerprint {
  uint64_t device = 0;
  uint64_t inode = 0;
  int64_t size = -1;
  int64_t modified_ns = 0;
  bool operator==(const FileFingerprint& other) const {
    return device == other.device && inode == other.inode &&
           size == other.size && modified_ns == other.modified_ns;
  }
  bool operator!=(const FileFingerprint& other) const {
    return !(*this == other);
  }
};

struct RepositoryVersion {
  int64_t version = 0;
  std::string directory;
  // The one *.mugl regular file in the directory; empty when `problem` says
  // why there is none to load (no .mugl file, or several).
  std::string checkpoint_path;
  std::string problem;
  FileFingerprint fingerprint;  // of checkpoint_path
};

struct RepositoryModel {
  std::string name;
  // Set when DIR/<model> could not be listed (then `versions` says nothing).
  std::string error;
  std::vector<RepositoryVersion> versions;  // increasing version
  bool has_labels_file = false;
  // Label -> version from the labels file (empty without one). When the file
  // is malformed, `labels_error` says how and `labels` is empty.
  std::map<std::string, int64_t> labels;
  std::string labels_error;
};

// InvalidArgument (naming the field "model") unless `name` is a valid model
// name.
absl::Status ValidateModelName(absl::string_view name);

// A version directory's name as a version, or nullopt if it is not one
// (leading zeros, signs and out-of-range numbers are not versions).
std::optional<int64_t> ParseVersionDirectoryName(absl::string_view name);

// A label: 1 to 128 characters of [A-Za-z0-9._-], starting with a letter (so
// that a label is never read as a version number).
absl::Status ValidateLabelName(absl::string_view label);

// Parses a labels file: one "<label> <version>" per line, blank lines and
// "#" comments allowed; a label at most once. InvalidArgument naming the line.
absl::StatusOr<std::map<std::string, int64_t>> ParseLabelsFile(
    absl::string_view text);
// The text ParseLabelsFile reads back as `labels`.
std::string FormatLabelsFile(const std::map<std::string, int64_t>& labels);

// Every model of the repository at `root`, by name. NotFound if `root` does
// not exist, InvalidArgument if it is not a directory; a model or version
// directory that cannot be read is reported in its entry, not as an error.
absl::StatusOr<std::vector<RepositoryModel>> ScanModelRepository(
    const std::string& root);

// A version being written: fill `directory` (e.g. write `checkpoint_path`),
// then Commit. Destroyed without Commit, it removes what it staged.
class StagedVersion {
 public:
  // Creates DIR/<model> if needed and a fresh staging directory inside it.
  static absl::StatusOr<StagedVersion> Create(const std::string& root,
                                              const std::string& model);
  StagedVersion(StagedVersion&& other) noexcept;
  StagedVersion& operator=(StagedVersion&& other) noexcept;
  StagedVersion(const StagedVersion&) = delete;
  StagedVersion& operator=(const StagedVersion&) = delete;
  ~StagedVersion();

  const std::string& directory() const { return directory_; }
  // Where the version's checkpoint goes: directory()/model.mugl.
  std::string checkpoint_path() const;

  // Renames the staging directory to DIR/<model>/<N>, N = one more than the
  // highest version there (trying the next N when another writer took it),
  // and flushes DIR/<model>. Returns N. Call once.
  absl::StatusOr<int64_t> Commit();

 private:
  StagedVersion(std::string model_dir, std::string directory)
      : model_dir_(std::move(model_dir)), directory_(std::move(directory)) {}
  void Discard();

  std::string model_dir_;
  std::string directory_;  // empty once committed or discarded
};

// Copies the checkpoint at `source` into a new version of `model` (through a
// StagedVersion). Returns the version.
absl::StatusOr<int64_t> AddVersionFromFile(const std::string& root,
                                           const std::string& model,
                                           const std::string& source);

// Rewrites DIR/<model>/labels atomically with `labels` (creating
// DIR/<model> if needed).
absl::Status WriteLabelsFile(const std::string& root, const std::string& model,
                             const std::map<std::string, int64_t>& labels);

}  // namespace mugl

#endif  // MUGL_MOTION_MODEL_REPOSITORY_LAYOUT_H_
