// Randomly initialised MUGL checkpoints with a synthetic manifest, for tests,
// benchmarks and training from scratch when no published release is at hand.
// Stateless; thread-safe (weights come from a local generator seeded from
// `seed`, not from LibTorch's global one).
#ifndef MUGL_MODEL_RANDOM_CHECKPOINT_H_
#define MUGL_MODEL_RANDOM_CHECKPOINT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "model/checkpoint.h"

namespace mugl {

// A valid manifest for the published architecture with synthetic content:
// class names "class_000".."class_119", the published two-person labels
// (19, 49..55, 57..59, 105..119), a simple 24-joint rest pose on the published
// tree, three viewpoints, threshold 0.975, 7.5 fps, provenance "random".
Manifest SyntheticManifest(const std::string& model_version);

// The network with LibTorch's default initialisation scheme from `seed` (the
// same seed gives the same weights), in eval-mode state dict form, with
// `manifest`.
absl::StatusOr<Checkpoint> MakeRandomCheckpoint(const Manifest& manifest,
                                                uint64_t seed);

}  // namespace mugl

#endif  // MUGL_MODEL_RANDOM_CHECKPOINT_H_
