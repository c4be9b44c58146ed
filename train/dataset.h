// Training data in the published pipeline's HDF5 layout (see
// ../shared/mugl-official/ARCHITECTURE.md, "Training recipe"), read and
// written with Debian's HDF5 C library:
//
//   rot6d      (N, 64, 288)   6-D rotations, 2 people x 24 joints x 6
//   mask       (N, 64, 144)   1 on a person's valid frames (72 per person)
//   y          (N, 120)       one-hot class
//   root       (N, 64, 2, 3)  each person's root trajectory, metres
//   seq        (N, 64)        target length curve
//   mean_pose  (N, 144)       each person's rest pose (24 x 3 per person)
//
// Any numeric element type is accepted on read (h5py's booleans too) and
// converted to float; the writer uses float32 (uint8 for mask and y).
//
// Who may call it: the trainer, evaluation, mugl-sample and tests. The
// functions are thread-safe with respect to each other only when they touch
// different files (HDF5's serial library is built thread-safe on Debian, but
// one file must not be written while it is read). Never throws.
#ifndef MUGL_TRAIN_DATASET_H_
#define MUGL_TRAIN_DATASET_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace mugl {

struct DatasetDims {
  static constexpr int kFrames = 64;
  static constexpr int kPeople = 2;
  static constexpr int kJoints = 24;
  static constexpr int kClasses = 120;
  static constexpr int kPose = kPeople * kJoints * 6;      // 288
  static constexpr int kMask = kPeople * kJoints * 3;      // 144
  static constexpr int kRestPose = kPeople * kJoints * 3;  // 144
};

// A whole data file in memory, row-major as in the file.
struct MotionDataset {
  int64_t size = 0;
  std::vector<float> rot6d;      // size x 64 x 288
  std::vector<float> mask;       // size x 64 x 144, each 0 or 1
  std::vector<int> labels;       // size: the class of each one-hot row of y
  std::vector<float> root;       // size x 64 x 2 x 3
  std::vector<float> seq;        // size x 64
  std::vector<float> mean_pose;  // size x 144
  // Derived on read (and by Finalize): person 1's valid frames, the number
  // of frames t whose mask[t, 0] is 1.
  std::vector<int> lengths;

  // Sizes every array for `n` samples (zero-filled).
  void Resize(int64_t n);
  // Recomputes `lengths` from `mask`.
  void ComputeLengths();
};

// Checks what ReadMotionDataset checks, on data in memory: array sizes, no
// NaN or infinity, mask entries 0 or 1, person 1's length in [1, 64],
// labels in [0, 120), seq in [0, 1]. InvalidArgument naming the dataset and
// the sample index, e.g. "dataset 'rot6d', sample 17, frame 3: NaN".
absl::Status ValidateMotionDataset(const MotionDataset& data);

// Reads and checks a file. NotFound if it does not exist; InvalidArgument for
// a missing dataset, a wrong shape or rank ("dataset 'mask' has shape (10, 64,
// 140), expected (N, 64, 144)"), a shape whose data the file does not hold
// (checked before anything is allocated for it), data stored outside the
// file (external or virtual datasets), datasets that disagree on N, y rows
// that are not one-hot, and everything ValidateMotionDataset refuses; the
// message starts with the path.
absl::StatusOr<MotionDataset> ReadMotionDataset(const std::string& path);

// Validates, then writes `data` to a temporary in path's folder and renames
// it to `path` (AtomicFileWriter). Internal if it cannot be written; `path`
// is then untouched and the temporary removed.
absl::Status WriteMotionDataset(const std::string& path,
                                const MotionDataset& data);

// Number of samples in a file, from the shape of its rot6d dataset, without
// reading it.
absl::StatusOr<int64_t> PeekMotionDatasetSize(const std::string& path);

}  // namespace mugl

#endif  // MUGL_TRAIN_DATASET_H_
