// Checkpoint files for the server's tests: small randomly initialised ones
// (SyntheticManifest, fast to make) and the published weights imported to a
// native checkpoint. Files are made once and cached under the build tree, so
// the many test processes ctest starts share them. Torch-free header; the one
// LibTorch TU is test_checkpoints.cc.
//
// Thread-safe (files appear atomically by rename).
#ifndef MUGL_TESTS_SERVER_TEST_CHECKPOINTS_H_
#define MUGL_TESTS_SERVER_TEST_CHECKPOINTS_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace mugl::testing {

// Path of a random checkpoint with model_version `version` and weights from
// `seed` (made on first use).
absl::StatusOr<std::string> RandomCheckpointFile(const std::string& version,
                                                 uint64_t seed);

// Path of the published weights (SharedDir()) imported as a native
// checkpoint. NotFound if the release is absent (callers skip first with
// MUGL_SKIP_WITHOUT_SHARED("model_199.pt")).
absl::StatusOr<std::string> PublishedCheckpointFile();

// A new empty directory under the system's temporary directory.
std::string MakeTempDir();

// Drops `checkpoint` into the model repository at `root` as version
// `version` of `model` the way an operator would: copied into a staging
// directory, then renamed to DIR/<model>/<version> (so a watcher sees the
// whole version or none).
absl::Status DropInVersion(const std::string& root, const std::string& model,
                           int64_t version, const std::string& checkpoint);

// Reads and writes whole files (for corrupting copies in tests).
absl::StatusOr<std::string> ReadFileBytes(const std::string& path);
absl::Status WriteFileBytes(const std::string& path, const std::string& bytes);

}  // namespace mugl::testing

#endif  // MUGL_TESTS_SERVER_TEST_CHECKPOINTS_H_
