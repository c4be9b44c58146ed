#include "server/models/model_version_state.h"

namespace mugl::server {

absl::string_view VersionStateName(VersionState state) {
  switch (state) {
    case VersionState::kLoading:
      return "loading";
    case VersionState::kAvailable:
      return "available";
    case VersionState::kUnloading:
      return "unloading";
    case VersionState::kFailed:
      return "failed";
  }
  return "unknown";
}

bool IsLegalVersionTransition(VersionState from, VersionState to) {
  switch (from) {
    case VersionState::kLoading:
      return to == VersionState::kAvailable || to == VersionState::kFailed;
    case VersionState::kAvailable:
      return to == VersionState::kUnloading;
    case VersionState::kFailed:
      return to == VersionState::kLoading || to == VersionState::kFailed;
    case VersionState::kUnloading:
      return false;
  }
  return false;
}

}  // namespace mugl::server
