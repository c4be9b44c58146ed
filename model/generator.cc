#include "model/generator.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "absl/strings/str_cat.h"
#include "model/checkpoint.h"
#include "model/counter_rng.h"
#include "model/fast_decoder.h"
#include "model/fast_rotation.h"
#include "model/mugl_net.h"
#include "model/torch_guard.h"
#include "model/worker_pool.h"
#include "motion/frame.h"
#include "motion/rotation.h"
#include "motion/status_macros.h"
#include "motion/upsample.h"

extern "C" void openblas_set_num_threads(int num_threads);

namespace mugl {
namespace {

constexpr int kLatent = NetDims::kLatent;
constexpr int kFrames = NetDims::kFrames;
constexpr int kJoints = NetDims::kJoints;
constexpr int kPose = NetDims::kPoseDim;
constexpr int kRoot = NetDims::kRootDim;
constexpr int kUpsampleFactor = 4;

absl::Status CheckSizesArePublished(const ArchitectureSizes& s) {
  if (s.num_classes != NetDims::kClasses || s.num_people != NetDims::kPeople ||
      s.num_joints != NetDims::kJoints || s.num_frames != NetDims::kFrames ||
      s.latent_dim != NetDims::kLatent ||
      s.num_components != NetDims::kComponents) {
    return absl::InvalidArgumentError(absl::StrCat(
        "checkpoint sizes (classes ", s.num_classes, ", people ", s.num_people,
        ", joints ", s.num_joints, ", frames ", s.num_frames, ", latent ",
        s.latent_dim, ", components ", s.num_components,
        ") differ from the MUGL architecture this build serves (120, 2, 24, "
        "64, 352, 120)"));
  }
  return absl::OkStatus();
}

}  // namespace

struct Generator::Impl {
  GeneratorOptions options;
  MuglNet net;
  std::unique_ptr<FastDecoder> fast;
  std::vector<float> prior_mean;    // K x 352
  std::vector<float> prior_stddev;  // K x 352
  std::unique_ptr<WorkerPool> pool;

  // Runs fn(begin, end) over `count` items split into one contiguous chunk
  // per thread.
  void ForChunks(int count, const std::function<void(int, int)>& fn) const {
    const int chunks = std::max(1, std::min(count, pool->threads()));
    pool->ParallelFor(chunks, [&](int chunk) {
      const int begin = static_cast<int>(int64_t(count) * chunk / chunks);
      const int end = static_cast<int>(int64_t(count) * (chunk + 1) / chunks);
      if (begin < end) fn(begin, end);
    });
  }
};

Generator::Generator(std::unique_ptr<Impl> impl, Manifest manifest,
                     Skeleton skeleton, std::string checksum)
    : impl_(std::move(impl)),
      manifest_(std::move(manifest)),
      skeleton_(std::move(skeleton)),
      content_checksum_(std::move(checksum)) {}

Generator::~Generator() = default;

absl::StatusOr<std::unique_ptr<Generator>> Generator::Create(
    const Checkpoint& checkpoint, const GeneratorOptions& options) {
  const Manifest& manifest = checkpoint.manifest;
  MUGL_RETURN_IF_ERROR(ValidateManifest(manifest));
  MUGL_RETURN_IF_ERROR(CheckSizesArePublished(manifest.sizes));
  MUGL_ASSIGN_OR_RETURN(Skeleton skeleton,
                        MakeSkeleton(manifest.rest_pose, manifest.parents));

  auto impl = std::make_unique<Impl>();
  impl->options = options;
  const int threads =
      options.num_threads > 0
          ? options.num_threads
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  impl->pool = std::make_unique<WorkerPool>(threads);
  MUGL_RETURN_IF_ERROR(impl->net->LoadStateDict(checkpoint.weights));
  MUGL_RETURN_IF_ERROR(RunTorchGuarded("preparing the prior", [&]() {
    torch::NoGradGuard no_grad;
    impl->net->eval();
    torch::Tensor mean = impl->net->PriorMeans().contiguous();
    torch::Tensor stddev =
        torch::sqrt(impl->net->PriorVariances()).contiguous();
    impl->prior_mean.assign(mean.data_ptr<float>(),
                            mean.data_ptr<float>() + mean.numel());
    impl->prior_stddev.assign(stddev.data_ptr<float>(),
                              stddev.data_ptr<float>() + stddev.numel());
    return absl::OkStatus();
  }));
  if (options.path == DecodePath::kFast) {
    // The fast path calls no BLAS (fast_matmul.h) and runs on the
    // generator's worker pool (impl->pool); OpenBLAS is kept to one thread
    // as before, so that its threads cannot contend with the pool's.
    openblas_set_num_threads(1);
    MUGL_ASSIGN_OR_RETURN(impl->fast, FastDecoder::Create(*impl->net));
  }
  return std::unique_ptr<Generator>(new Generator(std::move(impl), manifest,
                                                  std::move(skeleton),
                                                  ContentChecksum(checkpoint)));
}

absl::StatusOr<std::unique_ptr<Generator>> Generator::Load(
    const std::string& path, const GeneratorOptions& options) {
  MUGL_ASSIGN_OR_RETURN(Checkpoint checkpoint, ReadCheckpoint(path));
  return Create(checkpoint, options);
}

absl::Status Generator::Validate(const MotionSpec& spec) const {
  if (spec.class_id < 0 || spec.class_id >= num_classes()) {
    return absl::InvalidArgumentError(absl::StrCat("class_id ", spec.class_id,
                                                   " is out of range [0, ",
                                                   num_classes() - 1, "]"));
  }
  if (spec.viewpoint < 0 || spec.viewpoint >= num_viewpoints()) {
    return absl::InvalidArgumentError(absl::StrCat("viewpoint ", spec.viewpoint,
                                                   " is out of range [0, ",
                                                   num_viewpoints() - 1, "]"));
  }
  if (spec.index < 0) {
    return absl::InvalidArgumentError("index must not be negative");
  }
  return absl::OkStatus();
}

void Generator::SampleLatent(uint64_t seed, int64_t index, float* latent,
                             int* component) const {
  CounterRng rng(seed, static_cast<uint64_t>(index));
  const int k =
      static_cast<int>(rng.UniformInt(manifest_.sizes.num_components));
  const float* mean =
      impl_->prior_mean.data() + static_cast<size_t>(k) * kLatent;
  const float* stddev =
      impl_->prior_stddev.data() + static_cast<size_t>(k) * kLatent;
  double normals[kLatent];
  rng.Normals(kLatent, normals);
  for (int j = 0; j < kLatent; ++j) {
    latent[j] = mean[j] + stddev[j] * static_cast<float>(normals[j]);
  }
  if (component) *component = k;
}

absl::Status Generator::DecodeChunk(
    int count, const float* latents, const int* class_ids, const float* views,
    bool all_frames, RawDecode* out,
    const std::function<void(const int* motions, int m)>& decoded) const {
  out->count = count;
  out->hidden.resize(static_cast<size_t>(count) * kLatent);
  out->seq.resize(static_cast<size_t>(count) * kFrames);
  out->rot6d.resize(static_cast<size_t>(count) * kFrames * kPose);
  out->root.resize(static_cast<size_t>(count) * kFrames * kRoot);
  out->lengths.resize(count);
  if (count == 0) return absl::OkStatus();

  if (impl_->fast) {
    thread_local DecoderWorkspace workspace;
    FastDecoder::FrameLimit limit{manifest_.length_threshold,
                                  out->lengths.data()};
    impl_->fast->Decode(count, latents, class_ids, views, out->hidden.data(),
                        out->seq.data(), out->rot6d.data(), out->root.data(),
                        &workspace, all_frames ? nullptr : &limit,
                        all_frames ? nullptr : decoded);
    if (!all_frames) return absl::OkStatus();  // lengths are set
  } else {
    MUGL_RETURN_IF_ERROR(RunTorchGuarded("plain decode", [&]() {
      torch::NoGradGuard no_grad;
      torch::Tensor z = torch::from_blob(const_cast<float*>(latents),
                                         {count, kLatent}, torch::kFloat32);
      torch::Tensor v =
          torch::from_blob(const_cast<float*>(views),
                           {count, NetDims::kViewDim}, torch::kFloat32);
      torch::Tensor cls =
          torch::from_blob(const_cast<int*>(class_ids), {count}, torch::kInt32)
              .to(torch::kInt64);
      torch::Tensor y =
          torch::one_hot(cls, NetDims::kClasses).to(torch::kFloat32);
      DecoderOutput d = impl_->net->Decode(z, y, v);
      auto copy = [](const torch::Tensor& t, std::vector<float>* dst) {
        torch::Tensor c = t.contiguous();
        std::copy(c.data_ptr<float>(), c.data_ptr<float>() + c.numel(),
                  dst->begin());
      };
      copy(d.hidden, &out->hidden);
      copy(d.seq, &out->seq);
      copy(d.rot6d, &out->rot6d);
      copy(d.root, &out->root);
      return absl::OkStatus();
    }));
  }
  for (int i = 0; i < count; ++i) {
    out->lengths[i] =
        LengthFromCurve(out->seq.data() + static_cast<size_t>(i) * kFrames,
                        kFrames, manifest_.length_threshold);
  }
  if (decoded) {
    std::vector<int> all(count);
    for (int i = 0; i < count; ++i) all[i] = i;
    decoded(all.data(), count);
  }
  return absl::OkStatus();
}

absl::StatusOr<RawDecode> Generator::DecodeRaw(
    absl::Span<const float> latents, absl::Span<const int> class_ids,
    absl::Span<const float> views) const {
  const size_t count = class_ids.size();
  if (latents.size() != count * kLatent ||
      views.size() != count * NetDims::kViewDim) {
    return absl::InvalidArgumentError(
        "DecodeRaw: want count x 352 latents and count x 6 views");
  }
  for (int c : class_ids) {
    if (c < 0 || c >= num_classes()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class_id ", c, " is out of range"));
    }
  }
  RawDecode raw;
  MUGL_RETURN_IF_ERROR(DecodeChunk(static_cast<int>(count), latents.data(),
                                   class_ids.data(), views.data(),
                                   /*all_frames=*/true, &raw));
  return raw;
}

absl::Status Generator::BuildMotion(const MotionSpec& spec, int length,
                                    const float* rot6d, const float* root,
                                    Motion* motion) const {
  Motion& m = *motion;
  m.index = spec.index;
  m.seed = spec.seed;
  m.class_id = spec.class_id;
  m.num_people = manifest_.class_num_people[spec.class_id];
  m.num_frames = length;
  m.fps = manifest_.fps;
  m.frame = CoordinateFrame::kCamera;
  m.viewpoint = spec.viewpoint;
  m.upsampled = spec.options.upsample;
  const int people = m.num_people;
  const size_t frames = m.num_frames;
  m.joints.resize(frames * people * kJoints * 3);
  m.trajectory.resize(frames * people * 3);
  // Upsampling interpolates the rotations, so it needs them even when the
  // caller does not.
  const bool rotations =
      spec.options.include_rotations || spec.options.upsample;
  if (rotations) m.rotations.resize(frames * people * kJoints * 4);
  float rotmats[kJoints * 9];
  for (size_t t = 0; t < frames; ++t) {
    for (int p = 0; p < people; ++p) {
      const size_t slot = t * people + p;
      FastRot6dToRotmatBatch(rot6d + t * kPose + p * kJoints * 6, kJoints,
                             rotmats);
      float* joints = m.joints.data() + slot * kJoints * 3;
      ForwardKinematics(skeleton_, rotmats, joints, nullptr);
      // Person 1 follows root[0:3]; person 2 is displaced by root[3:6] from
      // person 1.
      float* translation = m.trajectory.data() + slot * 3;
      for (int k = 0; k < 3; ++k) {
        translation[k] =
            root[t * kRoot + k] + (p == 1 ? root[t * kRoot + 3 + k] : 0.0f);
      }
      for (int j = 0; j < kJoints; ++j) {
        for (int k = 0; k < 3; ++k) joints[j * 3 + k] += translation[k];
      }
      if (rotations) {
        FastRotmatToQuaternionBatch(rotmats, kJoints,
                                    m.rotations.data() + slot * kJoints * 4);
      }
    }
  }
  if (spec.options.upsample) {
    MUGL_RETURN_IF_ERROR(UpsampleMotion(skeleton_, kUpsampleFactor, &m));
  }
  if (spec.options.frame == CoordinateFrame::kYUpCentered) {
    MUGL_RETURN_IF_ERROR(ConvertMotionFrame(&m, skeleton_));
  }
  if (!spec.options.include_rotations) {
    m.rotations.clear();
    m.rotations.shrink_to_fit();
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Motion>> Generator::Produce(
    absl::Span<const MotionSpec> specs, const float* given_latents) const {
  const int count = static_cast<int>(specs.size());
  for (const MotionSpec& spec : specs) MUGL_RETURN_IF_ERROR(Validate(spec));
  std::vector<Motion> motions(count);
  std::vector<absl::Status> failures(count);

  // Each thread takes a contiguous chunk: latents, decode, kinematics, all in
  // its own reused buffers, so the chunk stays in cache and nothing large is
  // allocated per call.
  auto run_chunk = [&](int begin, int end, ChunkBuffers* buffers) {
    const int n = end - begin;
    ChunkBuffers& b = *buffers;
    b.latents.resize(static_cast<size_t>(n) * kLatent);
    b.views.resize(static_cast<size_t>(n) * NetDims::kViewDim);
    b.classes.resize(n);
    for (int i = 0; i < n; ++i) {
      const MotionSpec& spec = specs[begin + i];
      float* latent = b.latents.data() + static_cast<size_t>(i) * kLatent;
      if (given_latents) {
        std::copy_n(given_latents + static_cast<size_t>(begin + i) * kLatent,
                    kLatent, latent);
      } else {
        SampleLatent(spec.seed, spec.index, latent, nullptr);
      }
      std::copy_n(manifest_.viewpoints.data() + spec.viewpoint * 6, 6,
                  b.views.data() + i * 6);
      b.classes[i] = spec.class_id;
    }
    // Each motion is finished (kinematics, layout) as soon as it is
    // decoded, while its rows are still in cache.
    auto build = [&](const int* decoded_motions, int m) {
      for (int k = 0; k < m; ++k) {
        const int i = decoded_motions[k];
        failures[begin + i] =
            BuildMotion(specs[begin + i], b.raw.lengths[i],
                        b.raw.rot6d.data() + size_t(i) * kFrames * kPose,
                        b.raw.root.data() + size_t(i) * kFrames * kRoot,
                        &motions[begin + i]);
      }
    };
    absl::Status decoded =
        DecodeChunk(n, b.latents.data(), b.classes.data(), b.views.data(),
                    /*all_frames=*/false, &b.raw, build);
    if (!decoded.ok()) {
      for (int i = 0; i < n; ++i) failures[begin + i] = decoded;
    }
  };
  if (impl_->fast) {
    impl_->ForChunks(count, [&](int begin, int end) {
      thread_local ChunkBuffers buffers;
      run_chunk(begin, end, &buffers);
    });
  } else {
    // The plain path parallelises inside LibTorch; one chunk.
    ChunkBuffers buffers;
    run_chunk(0, count, &buffers);
  }
  for (const absl::Status& s : failures) MUGL_RETURN_IF_ERROR(s);
  return motions;
}

absl::StatusOr<std::vector<Motion>> Generator::Generate(
    absl::Span<const MotionSpec> specs) const {
  return Produce(specs, nullptr);
}

absl::StatusOr<std::vector<Motion>> Generator::GenerateRequest(
    int class_id, uint64_t seed, int count, int viewpoint,
    const OutputOptions& options, int64_t first_index) const {
  if (count < 0) return absl::InvalidArgumentError("count must be >= 0");
  std::vector<MotionSpec> specs(count);
  for (int i = 0; i < count; ++i) {
    specs[i] = MotionSpec{class_id, viewpoint, seed, first_index + i, options};
  }
  return Generate(specs);
}

absl::StatusOr<std::vector<Motion>> Generator::DecodeLatents(
    absl::Span<const float> latents, absl::Span<const int> class_ids,
    int viewpoint, const OutputOptions& options) const {
  const size_t count = class_ids.size();
  if (latents.size() != count * kLatent) {
    return absl::InvalidArgumentError(
        absl::StrCat("latents: want ", count, " x ", kLatent, " values, got ",
                     latents.size()));
  }
  std::vector<MotionSpec> specs(count);
  for (size_t i = 0; i < count; ++i) {
    specs[i] = MotionSpec{class_ids[i], viewpoint, 0, static_cast<int64_t>(i),
                          options};
  }
  return Produce(specs, latents.data());
}

}  // namespace mugl
