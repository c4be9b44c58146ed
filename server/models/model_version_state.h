// The life of one version of a served model, and its legal transitions (as
// TF Serving's loader harness states):
//
//   (new) -> kLoading -> kAvailable -> kUnloading -> (gone)
//                  \-> kFailed -> kLoading (its file changed) ...
//                         \-> (gone: removed from the repository)
//
// Who may call it: the model registry (which enforces the transitions) and
// what reports states (ListModels, metrics). Stateless; thread-safe.
#ifndef MUGL_SERVER_MODELS_MODEL_VERSION_STATE_H_
#define MUGL_SERVER_MODELS_MODEL_VERSION_STATE_H_

#include "absl/strings/string_view.h"

namespace mugl::server {

enum class VersionState {
  kLoading,    // being read, verified and warmed up; not served
  kAvailable,  // served
  kUnloading,  // not served; calls that pinned it finish on it
  kFailed,     // its checkpoint was refused; kept with the error
};

inline constexpr VersionState kAllVersionStates[] = {
    VersionState::kLoading, VersionState::kAvailable, VersionState::kUnloading,
    VersionState::kFailed};

// "loading", "available", "unloading", "failed".
absl::string_view VersionStateName(VersionState state);

// Whether a version may go from `from` to `to`.
bool IsLegalVersionTransition(VersionState from, VersionState to);

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODELS_MODEL_VERSION_STATE_H_
