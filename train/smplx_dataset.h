// mugl-dataset's engine: SMPL-X motion files (AMASS's layout, or ours from
// `--format smplx`) listed in a manifest (train/smplx_manifest.h) become
// training data in the published HDF5 layout (train/dataset.h), the inverse
// of the SMPL-X export (docs/formats.md, "SMPL-X"; docs/training.md,
// "Training on your own SMPL-X motion").
//
// Per person and frame, with M = A F (z-up files) or F (y-up files),
// F = diag(1, -1, -1), A = +90 degrees about x:
//   local rotations R_j (j >= 1) = Rodrigues(poses joint j), unchanged;
//   R_0 (camera) = M^T Rodrigues(root);
//   root joint in W: W0 = trans + J_0 (J = mugl_rest_joints, else J(betas)
//   of the body model);
//   root joint in the camera frame: p = M^T W0 + c, c = mugl_metadata's
//   camera_centre, else the offset that puts person 1's first kept frame at
//   the placement point;
//   the file's `root` = p - J_0 (the trajectory t, root joint = J_0 + t, as
//   train/dataset_distill.cc writes it); mean_pose = J.
// The motion is resampled from its frame rate to the checkpoint's (7.5 fps)
// by quaternion slerp of the rotations and linear interpolation of the root,
// starting at the manifest's start (or 0), ending at its end (or the file's
// last frame), cut to 64 frames; shorter motions repeat their last frame.
// mask, seq: as DistillDataset for the length L = the frames kept. A
// one-person class's person 2 is person 1's copy (rotations, root, rest
// joints: displacement 0) with mask 0.
//
// Callers: mugl-dataset, tests. Thread-safe (no shared state); never throws.
#ifndef MUGL_TRAIN_SMPLX_DATASET_H_
#define MUGL_TRAIN_SMPLX_DATASET_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "motion/body/body_model.h"
#include "motion/manifest.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"
#include "train/smplx_manifest.h"
#include "train/smplx_motion_file.h"

namespace mugl {

// Where person 1's root joint lands in the camera frame in the first kept
// frame when a file has no camera_centre and no --place-at is given: the
// median frame-0 root joint of data distilled from the published weights
// (docs/training.md explains the measurement), for one-person and
// two-person classes apart, since the model puts them differently.
// Measured on 2,400 samples (20 per class, seed 1, camera 0): one-person
// classes sit at the origin (trajectory ~ 0, so the root joint is at the
// rest pose's J_0); two-person classes about 2.9 m in front of the camera.
inline constexpr std::array<double, 3> kDefaultPlaceOnePerson = {0.005, -0.339,
                                                                 0.026};
inline constexpr std::array<double, 3> kDefaultPlaceTwoPerson = {0.098, -0.493,
                                                                 2.884};

struct SmplxDatasetOptions {
  // The up axis of files whose mugl_metadata does not state one.
  SmplxFileUp default_up = SmplxFileUp::kZ;
  // Person 1's first-frame root joint in the camera frame (metres) for
  // files without camera_centre; unset: the defaults above.
  std::optional<std::array<double, 3>> place_at;
  double held_out_fraction = 0.0;  // in [0, 1)
  uint64_t seed = 1;               // keys the held-out shuffle
  SeqCurve curve = SeqCurve::kOverLengthMinusOne;
};

// What a sample needs of the model: its classes and frame rate.
struct SmplxTarget {
  std::vector<std::string> class_names;
  std::vector<int> class_num_people;  // 1 or 2 per class
  double fps = 7.5;                   // Manifest::fps
};

SmplxTarget SmplxTargetFromManifest(const Manifest& manifest);

// One converted sample (the arrays of one row of a MotionDataset).
struct SmplxSample {
  int class_id = 0;
  int length = 0;                // L, 1..64
  std::vector<float> rot6d;      // 64 x 288
  std::vector<float> mask;       // 64 x 144
  std::vector<float> root;       // 64 x 2 x 3
  std::vector<float> seq;        // 64
  std::vector<float> mean_pose;  // 144
};

// Converts one sample from files already read. `rest1`/`rest2` are each
// person's J (24 x 3); person2/rest2 are null for one-person classes.
// InvalidArgument for a person-2 file given for a one-person class or
// missing for a two-person one, files disagreeing on frame rate or frame
// count, a start past the motion's end, an end before its first kept frame,
// or a class id out of range. Messages name the files; the caller adds the
// manifest line.
absl::StatusOr<SmplxSample> ConvertSmplxSample(
    int class_id, const SmplxMotionFile& person1,
    const std::vector<double>& rest1, const SmplxMotionFile* person2,
    const std::vector<double>* rest2, std::optional<double> start_seconds,
    std::optional<double> end_seconds, const SmplxTarget& target,
    const SmplxDatasetOptions& options);

// A person's J: the file's mugl_rest_joints, else SmplxShapeJoints(body
// model, betas). InvalidArgument naming the file if it has neither and
// `body_model` is null, or if the betas do not fit the model.
absl::StatusOr<std::vector<double>> SmplxRestJoints(
    const SmplxMotionFile& file, const SmplxBodyModel* body_model);

struct SmplxDatasetParts {
  MotionDataset train;
  MotionDataset held_out;  // empty unless held_out_fraction > 0
};

// Reads every manifest entry's files, resolves its class, converts it and
// splits the samples: per class, round(fraction * n) of its n samples go to
// the held-out part, chosen by a shuffle keyed by (seed, class); both parts
// keep the manifest's order. Any problem stops it: InvalidArgument (or the
// file's NotFound...) "<manifest> line N (<class>): <file>: <problem>".
absl::StatusOr<SmplxDatasetParts> BuildSmplxDataset(
    const std::vector<SmplxManifestEntry>& entries,
    const std::string& manifest_name, const SmplxTarget& target,
    const SmplxBodyModel* body_model, const SmplxDatasetOptions& options);

// Writes the parts: just `path` when there is no held-out part, else
// OUT.train.h5 and OUT.heldout.h5 (OUT = path without ".h5"). Both are
// validated before either is written, each is written atomically, and if
// the second write fails the first file is removed. Returns the paths.
absl::StatusOr<std::vector<std::string>> WriteSmplxDataset(
    const std::string& path, const SmplxDatasetParts& parts, bool split);

}  // namespace mugl

#endif  // MUGL_TRAIN_SMPLX_DATASET_H_
