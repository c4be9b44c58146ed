// Makes training data from a checkpoint: motions drawn from its prior,
// decoded by the Generator, and stored in the published HDF5 layout
// (dataset.h), split into a training and a held-out part. With the
// published weights this gives a 120-class, two-person dataset with the
// real model's distribution, which can be shipped where NTU data cannot.
//
// For class c and sample i, the motion is request (seed, index c * K + i) of
// the generator (K = per_class), so a sample is a function of (checkpoint,
// seed, K, c, i) alone. Contents of each sample:
//   rot6d      the decoded 6-D rotations, all 64 frames;
//   root       person 1: root[0:3]; person 2: root[0:3] + root[3:6];
//   seq        the target curve of the decoded length L (see SeqCurve);
//   mask       person 1: 1 on frames t < L; person 2: the same for two-person
//              classes, all 0 for one-person classes (their person 2 is not
//              meaningful, so no loss is taken on it);
//   mean_pose  the checkpoint's rest pose, for both people.
// The held-out part of each class is round(fraction * K) samples chosen by a
// shuffle keyed by (seed, class).
//
// Who may call it: mugl-sample, tests, benchmarks. Thread-safe (the
// Generator is).
#ifndef MUGL_TRAIN_DATASET_DISTILL_H_
#define MUGL_TRAIN_DATASET_DISTILL_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "model/generator.h"
#include "train/dataset.h"

namespace mugl {

enum class SeqCurve {
  kOverLengthMinusOne,  // n / (L - 1) for n < L, then 1 (ARCHITECTURE.md)
  kOverLength,          // n / L for n < L, then 1 (the published
                        // preprocessing, after its 4x subsampling)
};

struct DistillOptions {
  int per_class = 10;
  uint64_t seed = 1;
  double held_out_fraction = 0.0;  // in [0, 1)
  int viewpoint = 0;               // camera; -1 cycles through all of them
  std::vector<int> classes;        // empty: every class
  SeqCurve curve = SeqCurve::kOverLengthMinusOne;
  int batch = 256;  // motions decoded per call
};

struct DistilledData {
  MotionDataset train;
  MotionDataset held_out;
};

absl::StatusOr<DistilledData> DistillDataset(const Generator& generator,
                                             const DistillOptions& options);

// The target length curve for length L (1..frames) into out[frames].
void TargetSeqCurve(int length, int frames, SeqCurve curve, float* out);

}  // namespace mugl

#endif  // MUGL_TRAIN_DATASET_DISTILL_H_
