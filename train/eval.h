// Evaluation of a checkpoint against held-out data: MMD-A and MMD-S
// (mmd.h) per class and overall, and length statistics per class.
//
// For each class of the held-out file with n samples, the generator makes n
// motions (request seed `seed`, indices 0..n-1, camera `viewpoint`), so both
// sets have the same size as the published metric code requires. Every
// motion, generated or held out, is compared as global 3-D joint positions
// in the camera frame (metres, 64 native frames): forward kinematics with
// the sample's rest pose plus each person's root trajectory; the people of
// the class only (person 1 for one-person classes: 72 values a frame; both
// for two-person classes: 144); frames at and after the motion's length
// repeat its last valid frame. Overall = mean (and standard deviation) over
// the evaluated classes of the per-class values; the same over the
// one-person classes and over the two-person classes (the checkpoint
// manifest's class_num_people, which also decides 72 or 144 values a frame).
// Each MMD is given twice: the published (biased) estimator and the unbiased
// one (mmd.h); a class's unbiased values are NaN when it has fewer than 2
// samples, and such classes are left out of the unbiased means.
//
// Who may call it: mugl-eval, tests. Thread-safe (the Generator is).
#ifndef MUGL_TRAIN_EVAL_H_
#define MUGL_TRAIN_EVAL_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "model/generator.h"
#include "train/dataset.h"

namespace mugl {

struct EvalOptions {
  uint64_t seed = 2024;      // of the generated motions (not the data's seed)
  int viewpoint = 0;         // camera of the generated motions
  int max_per_class = 0;     // use at most this many held-out samples (0: all)
  std::vector<int> classes;  // empty: every class in the data
};

struct LengthStats {
  double mean = 0, stddev = 0;
  int min = 0, median = 0, max = 0;
};

struct ClassEval {
  int class_id = 0;
  std::string name;
  int num_people = 1;
  int count = 0;  // held-out samples = generated motions
  double mmd_a = 0, mmd_s = 0;
  double mmd_a_unbiased = 0, mmd_s_unbiased = 0;  // NaN when count < 2
  LengthStats real_length, generated_length;
};

// Mean and standard deviation over a group of classes of the per-class
// values (the unbiased ones over the classes where they are defined).
struct MmdSummary {
  int classes = 0;
  double mmd_a_mean = 0, mmd_a_std = 0, mmd_s_mean = 0, mmd_s_std = 0;
  double mmd_a_unbiased_mean = 0, mmd_a_unbiased_std = 0;
  double mmd_s_unbiased_mean = 0, mmd_s_unbiased_std = 0;
};

// people 0: every class; 1 or 2: the classes with that many people.
MmdSummary SummarizeClasses(const std::vector<ClassEval>& classes, int people);

struct EvalReport {
  std::string model_version;
  std::string checkpoint_sha256;
  std::vector<ClassEval> classes;
  double mmd_a_mean = 0, mmd_a_std = 0, mmd_s_mean = 0, mmd_s_std = 0;
  double length_gap = 0;  // mean over classes of |mean gen - mean real|
  MmdSummary overall;     // the four means above and the unbiased ones
  MmdSummary one_person, two_person;
};

absl::StatusOr<EvalReport> Evaluate(const Generator& generator,
                                    const MotionDataset& held_out,
                                    const EvalOptions& options);

// A generated motion's joints, padded as described above (its last frame
// repeated): 64 x num_people x 24 x 3 floats appended to *out.
void MotionPositions(const Motion& m, std::vector<float>* out);

// Global positions of data sample i, padded as described above:
// 64 x people x 24 x 3 floats appended to *out.
void DatasetPositions(const MotionDataset& data, int64_t i, int people,
                      std::vector<float>* out);

LengthStats ComputeLengthStats(std::vector<int> lengths);

nlohmann::json EvalReportToJson(const EvalReport& report);
// A fixed-width table: one row per class, then the overall means, and
// those of the one-person and the two-person classes.
std::string EvalReportTable(const EvalReport& report);

// Each summary value of `report` divided by the first checkpoint's
// (`first`): {"mmd_a": .., "mmd_s": .., "mmd_a_unbiased": ..,
// "mmd_s_unbiased": .., "one_person": {the same four}, "two_person": {..}};
// null where the first's value is 0 or either is undefined.
nlohmann::json EvalRatioJson(const EvalReport& report, const EvalReport& first);

// Several checkpoints side by side, labelled (a), (b), ...: one row per
// group and measure (all, one-person, two-person classes; MMD-A, MMD-S and
// their unbiased values; the length gap), one column per checkpoint, then
// the ratio of each later one to (a): "(b)/(a)".
std::string EvalComparisonTable(const std::vector<EvalReport>& reports,
                                const std::vector<std::string>& names);

}  // namespace mugl

#endif  // MUGL_TRAIN_EVAL_H_
