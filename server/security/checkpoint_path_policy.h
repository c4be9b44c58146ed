// Which checkpoint paths the admin service may load: with a checkpoint
// directory configured, only files that resolve (symbolic links and ".."
// followed, by realpath) to a place inside it; without one, any path. Keeps
// LoadCheckpoint from reading arbitrary files on the server's disk.
//
// Who may call it: the admin service. Stateless; thread-safe.
#ifndef MUGL_SERVER_SECURITY_CHECKPOINT_PATH_POLICY_H_
#define MUGL_SERVER_SECURITY_CHECKPOINT_PATH_POLICY_H_

#include <string>

#include "absl/status/statusor.h"

namespace mugl::server {

inline constexpr size_t kMaxCheckpointPathBytes = 4096;

// The path to load for a LoadCheckpoint request. `checkpoint_dir` empty: the
// request's path as given. Otherwise a relative path is taken relative to
// `checkpoint_dir`, and the result must resolve inside its resolved form.
// Errors: INVALID_ARGUMENT (empty, too long or containing NUL);
// PERMISSION_DENIED (outside the directory); FAILED_PRECONDITION (the file
// does not exist, so it cannot be resolved). Messages start with "path: ".
absl::StatusOr<std::string> ResolveCheckpointPath(
    const std::string& checkpoint_dir, const std::string& requested);

}  // namespace mugl::server

#endif  // MUGL_SERVER_SECURITY_CHECKPOINT_PATH_POLICY_H_
