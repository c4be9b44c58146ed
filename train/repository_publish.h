// Publishing a trained checkpoint into a model repository (mugl-train
// --repository DIR --model NAME): the checkpoint becomes the next version of
// DIR/NAME atomically, in the layout motion/model_repository_layout.h
// describes and mugl-server --model_repository serves.
//
// Who may call it: mugl-train and tests. Thread-safe (no shared state);
// concurrent publishers of one model each get their own version.
#ifndef MUGL_TRAIN_REPOSITORY_PUBLISH_H_
#define MUGL_TRAIN_REPOSITORY_PUBLISH_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace mugl {

// Whether a run may publish into `root` as `model`, checked before training
// so that a mistake does not cost a run: both given or neither (OK), a valid
// model name, `root` an existing directory. InvalidArgument naming the flag.
absl::Status ValidatePublishTarget(const std::string& root,
                                   const std::string& model);

// Reads and verifies the checkpoint at `checkpoint_path`, writes it with
// WriteCheckpoint into a StagedVersion of `model` in `root` and commits it.
// Returns the version it became. Nothing is left behind on failure.
absl::StatusOr<int64_t> PublishCheckpointVersion(
    const std::string& checkpoint_path, const std::string& root,
    const std::string& model);

}  // namespace mugl

#endif  // MUGL_TRAIN_REPOSITORY_PUBLISH_H_
