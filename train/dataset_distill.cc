#include "train/dataset_distill.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "model/counter_rng.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;
constexpr int kLatent = 352;
// Keys the split's shuffle apart from the latents of the same seed.
constexpr uint64_t kSplitSalt = 0x9e3779b97f4a7c15ull;

}  // namespace

void TargetSeqCurve(int length, int frames, SeqCurve curve, float* out) {
  const double denom = curve == SeqCurve::kOverLength ? length : length - 1;
  for (int n = 0; n < frames; ++n) {
    if (n >= length) {
      out[n] = 1.0f;
    } else if (denom <= 0) {
      out[n] = 0.0f;  // L == 1: the single frame sits at 0
    } else {
      out[n] = static_cast<float>(std::min(1.0, n / denom));
    }
  }
}

absl::StatusOr<DistilledData> DistillDataset(const Generator& generator,
                                             const DistillOptions& options) {
  const Manifest& manifest = generator.manifest();
  if (options.per_class < 1) {
    return absl::InvalidArgumentError("per_class must be at least 1");
  }
  if (!(options.held_out_fraction >= 0.0 && options.held_out_fraction < 1.0)) {
    return absl::InvalidArgumentError("held_out_fraction must be in [0, 1)");
  }
  if (options.viewpoint < -1 ||
      options.viewpoint >= generator.num_viewpoints()) {
    return absl::InvalidArgumentError(
        absl::StrCat("viewpoint ", options.viewpoint, " is out of range"));
  }
  if (manifest.rest_pose.size() != DatasetDims::kJoints * 3) {
    return absl::FailedPreconditionError("checkpoint rest pose is not 24x3");
  }
  std::vector<int> classes = options.classes;
  if (classes.empty()) {
    for (int c = 0; c < generator.num_classes(); ++c) classes.push_back(c);
  }
  for (int c : classes) {
    if (c < 0 || c >= generator.num_classes()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class ", c, " is out of range"));
    }
  }
  const int k = options.per_class;
  const int held = static_cast<int>(std::lround(options.held_out_fraction * k));

  // Which (class, i) go where.
  struct Item {
    int class_id;
    int64_t index;
    bool held_out;
  };
  std::vector<Item> items;
  for (int c : classes) {
    std::vector<int> order(k);
    for (int i = 0; i < k; ++i) order[i] = i;
    CounterRng rng(options.seed ^ kSplitSalt, static_cast<uint64_t>(c));
    for (int i = k - 1; i > 0; --i) {
      std::swap(order[i], order[rng.UniformInt(static_cast<uint32_t>(i + 1))]);
    }
    std::vector<bool> is_held(k, false);
    for (int i = 0; i < held; ++i) is_held[order[i]] = true;
    for (int i = 0; i < k; ++i) {
      items.push_back({c, static_cast<int64_t>(c) * k + i, is_held[i]});
    }
  }
  DistilledData out;
  const int64_t n_held = static_cast<int64_t>(classes.size()) * held;
  out.train.Resize(static_cast<int64_t>(items.size()) - n_held);
  out.held_out.Resize(n_held);
  int64_t next_train = 0, next_held = 0;

  const int num_views = generator.num_viewpoints();
  for (size_t begin = 0; begin < items.size();
       begin += static_cast<size_t>(options.batch)) {
    const size_t end =
        std::min(items.size(), begin + static_cast<size_t>(options.batch));
    const int count = static_cast<int>(end - begin);
    std::vector<float> latents(static_cast<size_t>(count) * kLatent);
    std::vector<int> class_ids(count);
    std::vector<float> views(static_cast<size_t>(count) * 6);
    for (int j = 0; j < count; ++j) {
      const Item& item = items[begin + j];
      generator.SampleLatent(options.seed, item.index,
                             latents.data() + static_cast<size_t>(j) * kLatent,
                             nullptr);
      class_ids[j] = item.class_id;
      const int view = options.viewpoint >= 0
                           ? options.viewpoint
                           : static_cast<int>(item.index % num_views);
      std::copy_n(manifest.viewpoints.data() + view * 6, 6,
                  views.data() + j * 6);
    }
    MUGL_ASSIGN_OR_RETURN(RawDecode raw,
                          generator.DecodeRaw(latents, class_ids, views));
    for (int j = 0; j < count; ++j) {
      const Item& item = items[begin + j];
      MotionDataset& d = item.held_out ? out.held_out : out.train;
      const size_t s =
          static_cast<size_t>(item.held_out ? next_held++ : next_train++);
      const int length = raw.lengths[j];
      const bool two = manifest.class_num_people[item.class_id] >= 2;
      d.labels[s] = item.class_id;
      d.lengths[s] = length;
      std::copy_n(raw.rot6d.data() + static_cast<size_t>(j) * kT * 288,
                  kT * 288, d.rot6d.data() + s * kT * 288);
      TargetSeqCurve(length, kT, options.curve, d.seq.data() + s * kT);
      for (int t = 0; t < kT; ++t) {
        const float* r =
            raw.root.data() + (static_cast<size_t>(j) * kT + t) * 6;
        float* root = d.root.data() + (s * kT + t) * 6;
        for (int a = 0; a < 3; ++a) {
          root[a] = r[a];
          root[3 + a] = r[a] + r[3 + a];
        }
        float* mask = d.mask.data() + (s * kT + t) * 144;
        const float valid = t < length ? 1.0f : 0.0f;
        std::fill(mask, mask + 72, valid);
        std::fill(mask + 72, mask + 144, two ? valid : 0.0f);
      }
      std::copy(manifest.rest_pose.begin(), manifest.rest_pose.end(),
                d.mean_pose.data() + s * 144);
      std::copy(manifest.rest_pose.begin(), manifest.rest_pose.end(),
                d.mean_pose.data() + s * 144 + 72);
    }
  }
  return out;
}

}  // namespace mugl
