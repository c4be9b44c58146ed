// Generation of motions from a loaded MUGL checkpoint: latents drawn from the
// mixture prior by a counter-based generator keyed by (seed, index), decoded
// by the fast or the plain path, lengths from the length curve, forward
// kinematics, global trajectory, frames and upsampling (motion.h).
//
// Motion `index` of a request is a function of (checkpoint, class, viewpoint,
// seed, index, options) alone: not of the batch it is decoded in, its size,
// its position or the thread count. On the fast path the bytes are the same
// (fast_decoder.h: fixed-order products, position-independent kernels); the
// plain path may differ within 1e-5 (LibTorch's sums in another order).
//
// This header includes no LibTorch header, so the server may use it.
//
// Who may call it: the tools, the server's scheduler, training's evaluation
// and tests. A Generator is immutable after Create; every method is
// thread-safe (calls from several threads share its worker pool and run one
// after the other inside it).
#ifndef MUGL_MODEL_GENERATOR_H_
#define MUGL_MODEL_GENERATOR_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/kinematics.h"
#include "motion/manifest.h"
#include "motion/motion.h"

namespace mugl {

struct Checkpoint;  // model/checkpoint.h (includes LibTorch)

enum class DecodePath {
  // Folded BatchNorm, the products over batches in the project's own
  // fixed-order MatMul (fast_decoder.h, fast_matmul.h); no BLAS.
  kFast,
  // The LibTorch modules, layer by layer (mugl_net.h); LibTorch's products
  // run in OpenBLAS.
  kPlain,
};

struct GeneratorOptions {
  DecodePath path = DecodePath::kFast;
  // Threads one call may use (the caller's included); 0 = one per core.
  // The fast path splits each batch into contiguous chunks, one per thread;
  // the plain path uses LibTorch's own intra-op threads (at::set_num_threads).
  int num_threads = 0;
};

// The network's raw outputs for a batch, before kinematics. Row-major.
struct RawDecode {
  int count = 0;
  std::vector<float> hidden;  // count x 352
  std::vector<float> seq;     // count x 64
  std::vector<float> rot6d;   // count x 64 x 288
  std::vector<float> root;    // count x 64 x 6
  std::vector<int> lengths;   // count
};

class Generator {
 public:
  static absl::StatusOr<std::unique_ptr<Generator>> Create(
      const Checkpoint& checkpoint, const GeneratorOptions& options = {});
  // Reads and verifies a native checkpoint file (checkpoint.h), then Create.
  // Errors: NotFound, DataLoss (truncated or corrupt), InvalidArgument or
  // FailedPrecondition (malformed or incompatible).
  static absl::StatusOr<std::unique_ptr<Generator>> Load(
      const std::string& path, const GeneratorOptions& options = {});
  ~Generator();

  const Manifest& manifest() const { return manifest_; }
  const std::string& model_version() const { return manifest_.model_version; }
  // Hex sha256 of the checkpoint's content (its trailer).
  const std::string& content_checksum() const { return content_checksum_; }
  const Skeleton& skeleton() const { return skeleton_; }
  int num_classes() const { return manifest_.sizes.num_classes; }
  int num_viewpoints() const { return manifest_.num_viewpoints(); }

  // InvalidArgument naming the field if `spec` is out of range.
  absl::Status Validate(const MotionSpec& spec) const;

  // One motion per spec, in order. Specs may mix classes, seeds, viewpoints
  // and options.
  absl::StatusOr<std::vector<Motion>> Generate(
      absl::Span<const MotionSpec> specs) const;

  // Motions first_index .. first_index + count - 1 of a request.
  absl::StatusOr<std::vector<Motion>> GenerateRequest(
      int class_id, uint64_t seed, int count, int viewpoint,
      const OutputOptions& options, int64_t first_index = 0) const;

  // Decodes caller-given latents (count x 352): motion i uses latents row i,
  // class_ids[i]; Motion::index = i and Motion::seed = 0.
  absl::StatusOr<std::vector<Motion>> DecodeLatents(
      absl::Span<const float> latents, absl::Span<const int> class_ids,
      int viewpoint, const OutputOptions& options) const;

  // The network's outputs for given latents and view vectors (count x 6).
  absl::StatusOr<RawDecode> DecodeRaw(absl::Span<const float> latents,
                                      absl::Span<const int> class_ids,
                                      absl::Span<const float> views) const;

  // The latent (352 floats) of motion `index` of a request with `seed`, and
  // the mixture component it was drawn from.
  void SampleLatent(uint64_t seed, int64_t index, float* latent,
                    int* component) const;

 private:
  struct Impl;
  explicit Generator(std::unique_ptr<Impl> impl, Manifest manifest,
                     Skeleton skeleton, std::string checksum);

  // Per-thread scratch of Produce.
  struct ChunkBuffers {
    std::vector<float> latents, views;
    std::vector<int> classes;
    RawDecode raw;
  };

  // Decodes `count` motions on the calling thread. Unless all_frames, the
  // fast path writes only each motion's first `lengths[i]` frames of rot6d
  // and root (the frames its motion keeps); the rest are stale.
  // `decoded`, when set, is called with the indices of motions as soon as
  // they are decoded (the fast path: after each micro-batch, while their
  // rows are in cache; the plain path: all at the end).
  absl::Status DecodeChunk(int count, const float* latents,
                           const int* class_ids, const float* views,
                           bool all_frames, RawDecode* out,
                           const std::function<void(const int* motions, int m)>&
                               decoded = nullptr) const;
  // Kinematics, trajectory, upsampling and frame of one decoded motion.
  absl::Status BuildMotion(const MotionSpec& spec, int length,
                           const float* rot6d, const float* root,
                           Motion* motion) const;
  // Generate and DecodeLatents: latents sampled from each spec's (seed,
  // index), or taken from `given_latents` (count x 352) when not null.
  absl::StatusOr<std::vector<Motion>> Produce(
      absl::Span<const MotionSpec> specs, const float* given_latents) const;

  std::unique_ptr<Impl> impl_;
  Manifest manifest_;
  Skeleton skeleton_;
  std::string content_checksum_;
};

}  // namespace mugl

#endif  // MUGL_MODEL_GENERATOR_H_
