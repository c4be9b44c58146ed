#include "train/repository_publish.h"

#include <sys/stat.h>

#include <string>

#include "absl/strings/str_cat.h"
#include "model/checkpoint.h"
#include "motion/model_repository_layout.h"
#include "motion/status_macros.h"

namespace mugl {

absl::Status ValidatePublishTarget(const std::string& root,
                                   const std::string& model) {
  if (root.empty() && model.empty()) return absl::OkStatus();
  if (root.empty() || model.empty()) {
    return absl::InvalidArgumentError(
        "--repository and --model: give both (or neither)");
  }
  if (absl::Status valid = ValidateModelName(model); !valid.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--model: ", valid.message()));
  }
  struct stat info;
  if (stat(root.c_str(), &info) != 0 || !S_ISDIR(info.st_mode)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--repository: \"", root, "\" is not an existing directory"));
  }
  return absl::OkStatus();
}

absl::StatusOr<int64_t> PublishCheckpointVersion(
    const std::string& checkpoint_path, const std::string& root,
    const std::string& model) {
  MUGL_RETURN_IF_ERROR(ValidatePublishTarget(root, model));
  MUGL_ASSIGN_OR_RETURN(const Checkpoint checkpoint,
                        ReadCheckpoint(checkpoint_path));
  MUGL_ASSIGN_OR_RETURN(StagedVersion staged,
                        StagedVersion::Create(root, model));
  MUGL_RETURN_IF_ERROR(WriteCheckpoint(staged.checkpoint_path(), checkpoint));
  return staged.Commit();
}

}  // namespace mugl
