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
// the evaluated classes of the per-class values.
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
  LengthStats real_length, generated_length;
};

struct EvalReport {
  std::string model_version;
  std::string checkpoint_sha256;
  std::vector<ClassEval> classes;
  double mmd_a_mean = 0, mmd_a_std = 0, mmd_s_mean = 0, mmd_s_std = 0;
  double length_gap = 0;  // mean over classes of |mean gen - mean real|
};

absl::StatusOr<EvalReport> Evaluate(const Generator& generator,
                                    const MotionDataset& held_out,
                                    const EvalOptions& options);

// Global positions of data sample i, padded as described above:
// 64 x people x 24 x 3 floats appended to *out.
void DatasetPositions(const MotionDataset& data, int64_t i, int people,
                      std::vector<float>* out);

LengthStats ComputeLengthStats(std::vector<int> lengths);

nlohmann::json EvalReportToJson(const EvalReport& report);
// A fixed-width table: one row per class, then the overall means.
std::string EvalReportTable(const EvalReport& report);

}  // namespace mugl

#endif  // MUGL_TRAIN_EVAL_H_
