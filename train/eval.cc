#include "train/eval.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "motion/kinematics.h"
#include "motion/status_macros.h"
#include "train/mmd.h"

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;
constexpr int kJ = DatasetDims::kJoints;

void MeanStd(const std::vector<double>& v, double* mean, double* stddev) {
  *mean = 0;
  *stddev = 0;
  if (v.empty()) return;
  for (double x : v) *mean += x;
  *mean /= v.size();
  for (double x : v) *stddev += (x - *mean) * (x - *mean);
  *stddev = std::sqrt(*stddev / v.size());
}

// A generated motion's joints (length x people x 24 x 3), padded to 64
// frames by repeating the last one.
void PadMotion(const Motion& m, std::vector<float>* out) {
  const size_t frame = static_cast<size_t>(m.num_people) * kJ * 3;
  for (int t = 0; t < kT; ++t) {
    const int src = std::min(t, m.num_frames - 1);
    out->insert(out->end(), m.joints.begin() + src * frame,
                m.joints.begin() + (src + 1) * frame);
  }
}

}  // namespace

LengthStats ComputeLengthStats(std::vector<int> lengths) {
  LengthStats s;
  if (lengths.empty()) return s;
  std::sort(lengths.begin(), lengths.end());
  std::vector<double> as_double(lengths.begin(), lengths.end());
  MeanStd(as_double, &s.mean, &s.stddev);
  s.min = lengths.front();
  s.max = lengths.back();
  s.median = lengths[lengths.size() / 2];
  return s;
}

void DatasetPositions(const MotionDataset& data, int64_t i, int people,
                      std::vector<float>* out) {
  const size_t s = static_cast<size_t>(i);
  const int length = std::max(1, data.lengths[s]);
  std::vector<float> frame(static_cast<size_t>(people) * kJ * 3);
  std::vector<Skeleton> skeletons;
  for (int p = 0; p < people; ++p) {
    const float* rest = data.mean_pose.data() + s * 144 + p * 72;
    // The rest pose is finite (the data was validated), so this succeeds.
    skeletons.push_back(
        *MakeSkeleton(std::vector<float>(rest, rest + 72),
                      std::vector<int>(kMuglParents, kMuglParents + kJ)));
  }
  for (int t = 0; t < kT; ++t) {
    const int src = std::min(t, length - 1);
    for (int p = 0; p < people; ++p) {
      float* joints = frame.data() + p * kJ * 3;
      ForwardKinematicsRot6d(
          skeletons[p], data.rot6d.data() + (s * kT + src) * 288 + p * kJ * 6,
          joints);
      const float* root = data.root.data() + (s * kT + src) * 6 + p * 3;
      for (int j = 0; j < kJ; ++j) {
        for (int a = 0; a < 3; ++a) joints[j * 3 + a] += root[a];
      }
    }
    out->insert(out->end(), frame.begin(), frame.end());
  }
}

absl::StatusOr<EvalReport> Evaluate(const Generator& generator,
                                    const MotionDataset& held_out,
                                    const EvalOptions& options) {
  const Manifest& manifest = generator.manifest();
  std::map<int, std::vector<int64_t>> by_class;
  for (int64_t i = 0; i < held_out.size; ++i) {
    by_class[held_out.labels[i]].push_back(i);
  }
  std::vector<int> classes = options.classes;
  if (classes.empty()) {
    for (const auto& [c, members] : by_class) classes.push_back(c);
  }
  if (classes.empty()) {
    return absl::InvalidArgumentError("the held-out data has no samples");
  }
  const std::vector<double> bandwidths = PublishedBandwidths();
  EvalReport report;
  report.model_version = manifest.model_version;
  report.checkpoint_sha256 = generator.content_checksum();
  std::vector<double> mmd_a, mmd_s, gaps;
  for (int c : classes) {
    auto it = by_class.find(c);
    if (it == by_class.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class ", c, " has no held-out samples"));
    }
    if (c < 0 || c >= generator.num_classes()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class ", c, " is not in the checkpoint"));
    }
    std::vector<int64_t> members = it->second;
    if (options.max_per_class > 0 &&
        static_cast<int>(members.size()) > options.max_per_class) {
      members.resize(options.max_per_class);
    }
    const int n = static_cast<int>(members.size());
    ClassEval e;
    e.class_id = c;
    e.name = manifest.class_names[c];
    e.num_people = manifest.class_num_people[c];
    e.count = n;
    const int dim = e.num_people * kJ * 3;

    std::vector<float> real;
    std::vector<int> real_lengths;
    for (int64_t i : members) {
      DatasetPositions(held_out, i, e.num_people, &real);
      real_lengths.push_back(held_out.lengths[i]);
    }
    OutputOptions output;
    output.include_rotations = false;
    MUGL_ASSIGN_OR_RETURN(std::vector<Motion> motions,
                          generator.GenerateRequest(c, options.seed, n,
                                                    options.viewpoint, output));
    std::vector<float> generated;
    std::vector<int> generated_lengths;
    for (const Motion& m : motions) {
      PadMotion(m, &generated);
      generated_lengths.push_back(m.num_frames);
    }
    MUGL_ASSIGN_OR_RETURN(MmdResult a,
                          MmdA(generated, n, real, n, kT, dim, bandwidths));
    MUGL_ASSIGN_OR_RETURN(MmdResult s,
                          MmdS(generated, n, real, n, kT, dim, bandwidths));
    e.mmd_a = a.value;
    e.mmd_s = s.value;
    e.real_length = ComputeLengthStats(real_lengths);
    e.generated_length = ComputeLengthStats(generated_lengths);
    mmd_a.push_back(e.mmd_a);
    mmd_s.push_back(e.mmd_s);
    gaps.push_back(std::abs(e.generated_length.mean - e.real_length.mean));
    report.classes.push_back(std::move(e));
  }
  MeanStd(mmd_a, &report.mmd_a_mean, &report.mmd_a_std);
  MeanStd(mmd_s, &report.mmd_s_mean, &report.mmd_s_std);
  double unused;
  MeanStd(gaps, &report.length_gap, &unused);
  return report;
}

nlohmann::json EvalReportToJson(const EvalReport& r) {
  auto lengths = [](const LengthStats& s) {
    return nlohmann::json{{"mean", s.mean},
                          {"std", s.stddev},
                          {"min", s.min},
                          {"median", s.median},
                          {"max", s.max}};
  };
  nlohmann::json classes = nlohmann::json::array();
  for (const ClassEval& e : r.classes) {
    classes.push_back({{"class_id", e.class_id},
                       {"name", e.name},
                       {"num_people", e.num_people},
                       {"count", e.count},
                       {"mmd_a", e.mmd_a},
                       {"mmd_s", e.mmd_s},
                       {"real_length", lengths(e.real_length)},
                       {"generated_length", lengths(e.generated_length)}});
  }
  return {{"model_version", r.model_version},
          {"checkpoint_sha256", r.checkpoint_sha256},
          {"mmd_a", {{"mean", r.mmd_a_mean}, {"std", r.mmd_a_std}}},
          {"mmd_s", {{"mean", r.mmd_s_mean}, {"std", r.mmd_s_std}}},
          {"length_gap", r.length_gap},
          {"classes", classes}};
}

std::string EvalReportTable(const EvalReport& r) {
  std::string out = absl::StrFormat("%-5s %-28s %2s %5s %8s %8s  %-22s %-22s\n",
                                    "class", "name", "P", "n", "MMD-A", "MMD-S",
                                    "length held-out", "length generated");
  auto lengths = [](const LengthStats& s) {
    return absl::StrFormat("%5.1f+-%4.1f [%d..%d]", s.mean, s.stddev, s.min,
                           s.max);
  };
  for (const ClassEval& e : r.classes) {
    absl::StrAppendFormat(
        &out, "%5d %-28.28s %2d %5d %8.4f %8.4f  %-22s %-22s\n", e.class_id,
        e.name, e.num_people, e.count, e.mmd_a, e.mmd_s, lengths(e.real_length),
        lengths(e.generated_length));
  }
  absl::StrAppendFormat(
      &out,
      "overall (%d classes, mean+-std over classes): MMD-A %.4f+-%.4f  "
      "MMD-S %.4f+-%.4f  mean |length gap| %.2f frames\n",
      r.classes.size(), r.mmd_a_mean, r.mmd_a_std, r.mmd_s_mean, r.mmd_s_std,
      r.length_gap);
  return out;
}

}  // namespace mugl
