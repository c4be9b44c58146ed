#include "server/security/checkpoint_path_policy.h"

#include <climits>
#include <cstdlib>
#include <memory>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace mugl::server {
namespace {

// realpath(3), or nothing if the path does not resolve.
bool RealPath(const std::string& path, std::string* resolved) {
  std::unique_ptr<char, decltype(&std::free)> out(
      ::realpath(path.c_str(), nullptr), &std::free);
  if (out == nullptr) return false;
  *resolved = out.get();
  return true;
}

}  // namespace

absl::StatusOr<std::string> ResolveCheckpointPath(
    const std::string& checkpoint_dir, const std::string& requested) {
  if (requested.empty()) {
    return absl::InvalidArgumentError("path: must not be empty");
  }
  if (requested.size() > kMaxCheckpointPathBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("path: longer than ", kMaxCheckpointPathBytes, " bytes"));
  }
  if (requested.find('\0') != std::string::npos) {
    return absl::InvalidArgumentError("path: contains a NUL byte");
  }
  if (checkpoint_dir.empty()) return requested;

  std::string dir;
  if (!RealPath(checkpoint_dir, &dir)) {
    return absl::FailedPreconditionError(
        absl::StrCat("path: the server's checkpoint directory \"",
                     checkpoint_dir, "\" does not exist"));
  }
  const std::string joined =
      requested.front() == '/' ? requested : absl::StrCat(dir, "/", requested);
  std::string file;
  if (!RealPath(joined, &file)) {
    // Do not tell a missing file inside from one outside the directory:
    // refuse anything that is not lexically inside it.
    if (!absl::StartsWith(joined, absl::StrCat(dir, "/")) ||
        absl::StrContains(joined, "/../")) {
      return absl::PermissionDeniedError(
          "path: outside the server's checkpoint directory");
    }
    return absl::FailedPreconditionError(
        absl::StrCat("path: \"", requested, "\" does not exist"));
  }
  const std::string prefix = dir == "/" ? dir : absl::StrCat(dir, "/");
  if (!absl::StartsWith(file, prefix) || file.size() == prefix.size()) {
    return absl::PermissionDeniedError(
        "path: outside the server's checkpoint directory");
  }
  return file;
}

}  // namespace mugl::server
