#include "motion/model_repository_layout.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "motion/file_io.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

namespace fs = std::filesystem;

constexpr char kStagingPrefix[] = ".staging-";
constexpr char kCheckpointFileName[] = "model.mugl";
constexpr char kCheckpointSuffix[] = ".mugl";

bool IsNameCharacter(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '.' ||
         c == '_' || c == '-';
}

absl::Status ErrnoError(const std::string& what, int error) {
  const std::string message = absl::StrCat(what, ": ", std::strerror(error));
  switch (error) {
    case ENOENT:
      return absl::NotFoundError(message);
    case EACCES:
    case EPERM:
    case EROFS:
      return absl::PermissionDeniedError(message);
    default:
      return absl::InternalError(message);
  }
}

void FlushDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

FileFingerprint FingerprintOf(const struct stat& st) {
  FileFingerprint fingerprint;
  fingerprint.device = static_cast<uint64_t>(st.st_dev);
  fingerprint.inode = static_cast<uint64_t>(st.st_ino);
  fingerprint.size = static_cast<int64_t>(st.st_size);
  fingerprint.modified_ns =
      static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return fingerprint;
}

// The entries of `dir` (names only, "." and ".." left out), sorted.
absl::StatusOr<std::vector<std::string>> ListDirectory(const std::string& dir) {
  DIR* handle = ::opendir(dir.c_str());
  if (handle == nullptr)
    return ErrnoError(absl::StrCat("cannot read ", dir), errno);
  std::vector<std::string> names;
  while (struct dirent* entry = ::readdir(handle)) {
    const std::string name = entry->d_name;
    if (name != "." && name != "..") names.push_back(name);
  }
  ::closedir(handle);
  std::sort(names.begin(), names.end());
  return names;
}

RepositoryVersion ScanVersion(const std::string& directory, int64_t version) {
  RepositoryVersion entry;
  entry.version = version;
  entry.directory = directory;
  absl::StatusOr<std::vector<std::string>> names = ListDirectory(directory);
  if (!names.ok()) {
    entry.problem = std::string(names.status().message());
    return entry;
  }
  std::vector<std::string> checkpoints;
  for (const std::string& name : *names) {
    if (name.size() > std::strlen(kCheckpointSuffix) && name[0] != '.' &&
        absl::EndsWith(name, kCheckpointSuffix)) {
      checkpoints.push_back(name);
    }
  }
  if (checkpoints.empty()) {
    entry.problem = absl::StrCat("no *.mugl checkpoint in ", directory);
    return entry;
  }
  if (checkpoints.size() > 1) {
    entry.problem =
        absl::StrCat("more than one *.mugl checkpoint in ", directory, ": ",
                     absl::StrJoin(checkpoints, ", "));
    return entry;
  }
  const std::string path = JoinPath(directory, checkpoints.front());
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    entry.problem = std::string(
        ErrnoError(absl::StrCat("cannot stat ", path), errno).message());
    return entry;
  }
  if (!S_ISREG(st.st_mode)) {
    entry.problem = absl::StrCat(path, " is not a regular file");
    return entry;
  }
  entry.checkpoint_path = path;
  entry.fingerprint = FingerprintOf(st);
  return entry;
}

RepositoryModel ScanModel(const std::string& root, const std::string& name) {
  RepositoryModel model;
  model.name = name;
  const std::string dir = JoinPath(root, name);
  absl::StatusOr<std::vector<std::string>> names = ListDirectory(dir);
  if (!names.ok()) {
    model.error = std::string(names.status().message());
    return model;
  }
  for (const std::string& entry : *names) {
    const std::string path = JoinPath(dir, entry);
    if (entry == kLabelsFileName) {
      model.has_labels_file = true;
      absl::StatusOr<std::string> text = ReadWholeFile(path, 1 << 20);
      absl::StatusOr<std::map<std::string, int64_t>> labels =
          text.ok()
              ? ParseLabelsFile(*text)
              : absl::StatusOr<std::map<std::string, int64_t>>(text.status());
      if (labels.ok()) {
        model.labels = *std::move(labels);
      } else {
        model.labels_error =
            absl::StrCat(path, ": ", labels.status().message());
      }
      continue;
    }
    const std::optional<int64_t> version = ParseVersionDirectoryName(entry);
    if (!version.has_value()) continue;
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) continue;
    model.versions.push_back(ScanVersion(path, *version));
  }
  std::sort(model.versions.begin(), model.versions.end(),
            [](const RepositoryVersion& a, const RepositoryVersion& b) {
              return a.version < b.version;
            });
  return model;
}

// One more than the highest version directory in `model_dir` (1 if none).
absl::StatusOr<int64_t> NextVersion(const std::string& model_dir) {
  MUGL_ASSIGN_OR_RETURN(std::vector<std::string> names,
                        ListDirectory(model_dir));
  int64_t highest = 0;
  for (const std::string& name : names) {
    const std::optional<int64_t> version = ParseVersionDirectoryName(name);
    if (version.has_value()) highest = std::max(highest, *version);
  }
  if (highest == std::numeric_limits<int64_t>::max()) {
    return absl::OutOfRangeError(
        absl::StrCat(model_dir, " has the highest possible version"));
  }
  return highest + 1;
}

}  // namespace

absl::Status ValidateModelName(absl::string_view name) {
  if (name.empty() || name.size() > kMaxModelNameBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("model: a name is 1 to ", kMaxModelNameBytes,
                     " characters, not ", name.size()));
  }
  if (name[0] == '.' ||
      !std::all_of(name.begin(), name.end(), IsNameCharacter)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model: \"", absl::CHexEscape(name),
        "\" is not a model name (characters A-Z a-z 0-9 . _ -, not "
        "starting with a dot)"));
  }
  return absl::OkStatus();
}

std::optional<int64_t> ParseVersionDirectoryName(absl::string_view name) {
  if (name.empty() || name.size() > 19 || name[0] == '0' ||
      !std::all_of(name.begin(), name.end(), [](char c) {
        return absl::ascii_isdigit(static_cast<unsigned char>(c));
      })) {
    return std::nullopt;
  }
  int64_t version = 0;
  if (!absl::SimpleAtoi(name, &version) || version < 1) return std::nullopt;
  return version;
}

absl::Status ValidateLabelName(absl::string_view label) {
  if (label.empty() || label.size() > 128 ||
      !absl::ascii_isalpha(static_cast<unsigned char>(label[0])) ||
      !std::all_of(label.begin(), label.end(), IsNameCharacter)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "\"", absl::CHexEscape(label),
        "\" is not a label (1 to 128 characters A-Z a-z 0-9 . _ -, starting "
        "with a letter)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::map<std::string, int64_t>> ParseLabelsFile(
    absl::string_view text) {
  std::map<std::string, int64_t> labels;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != absl::string_view::npos) {
      line = line.substr(0, hash);
    }
    line = absl::StripAsciiWhitespace(line);
    if (line.empty()) continue;
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    auto fail = [&](absl::string_view why) {
      return absl::InvalidArgumentError(
          absl::StrCat("line ", line_number, ": ", why));
    };
    if (fields.size() != 2) {
      return fail("expected \"<label> <version>\"");
    }
    if (absl::Status valid = ValidateLabelName(fields[0]); !valid.ok()) {
      return fail(valid.message());
    }
    const std::optional<int64_t> version = ParseVersionDirectoryName(fields[1]);
    if (!version.has_value()) {
      return fail(absl::StrCat("\"", absl::CHexEscape(fields[1]),
                               "\" is not a version (an integer >= 1)"));
    }
    if (!labels.emplace(std::string(fields[0]), *version).second) {
      return fail(absl::StrCat("label \"", fields[0], "\" is set twice"));
    }
  }
  return labels;
}

std::string FormatLabelsFile(const std::map<std::string, int64_t>& labels) {
  std::string text;
  for (const auto& [label, version] : labels) {
    absl::StrAppend(&text, label, " ", version, "\n");
  }
  return text;
}

absl::StatusOr<std::vector<RepositoryModel>> ScanModelRepository(
    const std::string& root) {
  struct stat st;
  if (::stat(root.c_str(), &st) != 0) {
    return ErrnoError(absl::StrCat("model repository ", root), errno);
  }
  if (!S_ISDIR(st.st_mode)) {
    return absl::InvalidArgumentError(
        absl::StrCat("model repository ", root, " is not a directory"));
  }
  MUGL_ASSIGN_OR_RETURN(std::vector<std::string> names, ListDirectory(root));
  std::vector<RepositoryModel> models;
  for (const std::string& name : names) {
    if (!ValidateModelName(name).ok()) continue;
    const std::string path = JoinPath(root, name);
    if (::stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) continue;
    models.push_back(ScanModel(root, name));
  }
  return models;
}

absl::StatusOr<StagedVersion> StagedVersion::Create(const std::string& root,
                                                    const std::string& model) {
  MUGL_RETURN_IF_ERROR(ValidateModelName(model));
  struct stat st;
  if (::stat(root.c_str(), &st) != 0) {
    return ErrnoError(absl::StrCat("model repository ", root), errno);
  }
  const std::string model_dir = JoinPath(root, model);
  if (::mkdir(model_dir.c_str(), 0777) != 0 && errno != EEXIST) {
    return ErrnoError(absl::StrCat("cannot create ", model_dir), errno);
  }
  std::string pattern =
      JoinPath(model_dir, absl::StrCat(kStagingPrefix, "XXXXXX"));
  if (::mkdtemp(pattern.data()) == nullptr) {
    return ErrnoError(
        absl::StrCat("cannot create a staging directory in ", model_dir),
        errno);
  }
  // mkdtemp makes it 0700; a version is read by servers running as others.
  ::chmod(pattern.c_str(), 0755);
  return StagedVersion(model_dir, pattern);
}

StagedVersion::StagedVersion(StagedVersion&& other) noexcept
    : model_dir_(std::move(other.model_dir_)),
      directory_(std::exchange(other.directory_, std::string())) {}

StagedVersion& StagedVersion::operator=(StagedVersion&& other) noexcept {
  if (this != &other) {
    Discard();
    model_dir_ = std::move(other.model_dir_);
    directory_ = std::exchange(other.directory_, std::string());
  }
  return *this;
}

StagedVersion::~StagedVersion() { Discard(); }

void StagedVersion::Discard() {
  if (directory_.empty()) return;
  std::error_code ignored;
  fs::remove_all(directory_, ignored);
  directory_.clear();
}

std::string StagedVersion::checkpoint_path() const {
  return JoinPath(directory_, kCheckpointFileName);
}

absl::StatusOr<int64_t> StagedVersion::Commit() {
  if (directory_.empty()) {
    return absl::FailedPreconditionError("the staged version is gone");
  }
  FlushDirectory(directory_);
  for (int attempt = 0; attempt < 100; ++attempt) {
    MUGL_ASSIGN_OR_RETURN(const int64_t version, NextVersion(model_dir_));
    const std::string target = JoinPath(model_dir_, absl::StrCat(version));
    // Never onto an existing version (even an empty directory someone is
    // about to fill): EEXIST means another writer took the number; try the
    // next. File systems without RENAME_NOREPLACE get rename(2), which still
    // fails onto a non-empty directory (ENOTEMPTY).
    int renamed = ::renameat2(AT_FDCWD, directory_.c_str(), AT_FDCWD,
                              target.c_str(), RENAME_NOREPLACE);
    if (renamed != 0 && errno == EINVAL) {
      renamed = ::rename(directory_.c_str(), target.c_str());
    }
    if (renamed == 0) {
      directory_.clear();
      FlushDirectory(model_dir_);
      return version;
    }
    if (errno != ENOTEMPTY && errno != EEXIST) {
      const int error = errno;
      Discard();
      return ErrnoError(
          absl::StrCat("cannot rename the staged version to ", target), error);
    }
  }
  Discard();
  return absl::AbortedError(
      absl::StrCat("cannot add a version to ", model_dir_,
                   ": other writers kept taking the next number"));
}

absl::StatusOr<int64_t> AddVersionFromFile(const std::string& root,
                                           const std::string& model,
                                           const std::string& source) {
  MUGL_ASSIGN_OR_RETURN(StagedVersion staged,
                        StagedVersion::Create(root, model));
  MUGL_ASSIGN_OR_RETURN(std::string bytes,
                        ReadWholeFile(source, kNoFileSizeLimit));
  MUGL_RETURN_IF_ERROR(WriteFileAtomically(staged.checkpoint_path(), bytes));
  return staged.Commit();
}

absl::Status WriteLabelsFile(const std::string& root, const std::string& model,
                             const std::map<std::string, int64_t>& labels) {
  MUGL_RETURN_IF_ERROR(ValidateModelName(model));
  for (const auto& [label, version] : labels) {
    MUGL_RETURN_IF_ERROR(ValidateLabelName(label));
  }
  const std::string model_dir = JoinPath(root, model);
  MUGL_RETURN_IF_ERROR(EnsureDirectory(model_dir));
  return WriteFileAtomically(JoinPath(model_dir, kLabelsFileName),
                             FormatLabelsFile(labels));
}

}  // namespace mugl
