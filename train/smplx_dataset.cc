#include "train/smplx_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "absl/strings/str_cat.h"
#include "model/counter_rng.h"
#include "motion/body/shape_joints.h"
#include "motion/class_lookup.h"
#include "motion/rotation.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;
constexpr int kJ = DatasetDims::kJoints;
// Keys the split's shuffle apart from other uses of the same seed (the value
// DistillDataset uses, so the two tools split alike).
constexpr uint64_t kSplitSalt = 0x9e3779b97f4a7c15ull;
// Times within this many source frames of a frame are that frame.
constexpr double kFrameEps = 1e-6;

// Row-major 3x3 matrices in double.
using Mat3 = std::array<double, 9>;
using Quat = std::array<double, 4>;  // w, x, y, z

// M^T of the file's world: W -> camera is p = M^T W + c. For z-up files
// M = A F with A (x, y, z) -> (x, -z, y), so M (x, y, z) = (x, z, -y) and
// M^T (x, y, z) = (x, -z, y); for y-up files M = M^T = F = diag(1, -1, -1).
Mat3 WorldToCamera(SmplxFileUp up) {
  if (up == SmplxFileUp::kZ) return {1, 0, 0, 0, 0, -1, 0, 1, 0};
  return {1, 0, 0, 0, -1, 0, 0, 0, -1};
}

Mat3 MatMul(const Mat3& a, const Mat3& b) {
  Mat3 out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += a[i * 3 + k] * b[k * 3 + j];
      out[i * 3 + j] = s;
    }
  }
  return out;
}

std::array<double, 3> MatVec(const Mat3& m, const double* v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
          m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

// Axis-angle (angle times unit axis) to a unit quaternion.
Quat AxisAngleToQuat(const double* aa) {
  const double angle = std::sqrt(aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2]);
  if (angle < 1e-12) {
    // sin(a/2)/a -> 1/2: first order, then normalised.
    Quat q = {1.0, aa[0] * 0.5, aa[1] * 0.5, aa[2] * 0.5};
    const double n =
        std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= n;
    return q;
  }
  const double s = std::sin(angle * 0.5) / angle;
  return {std::cos(angle * 0.5), aa[0] * s, aa[1] * s, aa[2] * s};
}

Quat SlerpDouble(const Quat& q0, Quat q1, double t) {
  double dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  if (dot < 0) {
    for (double& c : q1) c = -c;
    dot = -dot;
  }
  Quat out;
  if (dot > 0.9999995) {
    for (int i = 0; i < 4; ++i) out[i] = q0[i] + t * (q1[i] - q0[i]);
  } else {
    const double theta = std::acos(std::min(1.0, dot));
    const double s = std::sin(theta);
    const double w0 = std::sin((1 - t) * theta) / s;
    const double w1 = std::sin(t * theta) / s;
    for (int i = 0; i < 4; ++i) out[i] = w0 * q0[i] + w1 * q1[i];
  }
  const double n = std::sqrt(out[0] * out[0] + out[1] * out[1] +
                             out[2] * out[2] + out[3] * out[3]);
  for (double& c : out) c /= n;
  return out;
}

Mat3 QuatToMat(const Quat& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),
          2 * (x * z + w * y),     2 * (x * y + w * z),
          1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),
          1 - 2 * (x * x + y * y)};
}

// One person at the model's frame rate, in the camera frame: per kept frame
// 24 local rotation matrices (the root's into the camera frame) and the root
// joint's camera position before the placement offset.
struct Resampled {
  int frames = 0;
  std::vector<Mat3> rotations;              // frames x 24
  std::vector<std::array<double, 3>> root;  // frames, M^T W0
};

// The source times kept: start, start + 1/fps_out, ... up to min(end, the
// last frame's time), at most kT of them.
absl::StatusOr<std::vector<double>> KeptTimes(
    const SmplxMotionFile& file, std::optional<double> start_seconds,
    std::optional<double> end_seconds, double fps_out) {
  const double duration = (file.num_frames - 1) / file.fps;
  const double start = start_seconds.value_or(0.0);
  const double end = std::min(end_seconds.value_or(duration), duration);
  if (start > duration + kFrameEps / file.fps) {
    return absl::InvalidArgumentError(absl::StrCat(
        file.source, ": the start ", start, " s is past the motion's end (",
        file.num_frames, " frames at ", file.fps, " fps: ", duration, " s)"));
  }
  std::vector<double> times;
  for (int k = 0; k < kT; ++k) {
    const double time = start + k / fps_out;
    if (time > end + kFrameEps / file.fps) break;
    times.push_back(time);
  }
  if (times.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(file.source, ": the window from ", start, " s to ", end,
                     " s keeps no frame"));
  }
  return times;
}

Resampled Resample(const SmplxMotionFile& file, const std::vector<double>& rest,
                   const std::vector<double>& times, SmplxFileUp up) {
  const Mat3 to_camera = WorldToCamera(up);
  Resampled out;
  out.frames = static_cast<int>(times.size());
  out.rotations.resize(times.size() * kJ);
  out.root.resize(times.size());
  for (size_t k = 0; k < times.size(); ++k) {
    const double s = times[k] * file.fps;
    int i0 = static_cast<int>(std::floor(s + kFrameEps));
    i0 = std::clamp(i0, 0, file.num_frames - 1);
    double frac = std::max(0.0, s - i0);
    if (frac < kFrameEps || i0 == file.num_frames - 1) frac = 0.0;
    const int i1 = frac > 0 ? i0 + 1 : i0;
    for (int j = 0; j < kJ; ++j) {
      const double* a0 =
          file.pose.data() + (static_cast<size_t>(i0) * kJ + j) * 3;
      const double* a1 =
          file.pose.data() + (static_cast<size_t>(i1) * kJ + j) * 3;
      Quat q = AxisAngleToQuat(a0);
      if (frac > 0) q = SlerpDouble(q, AxisAngleToQuat(a1), frac);
      Mat3 r = QuatToMat(q);
      if (j == 0) r = MatMul(to_camera, r);
      out.rotations[k * kJ + j] = r;
    }
    double w0[3];
    for (int a = 0; a < 3; ++a) {
      const double p0 = file.trans[static_cast<size_t>(i0) * 3 + a];
      const double p1 = file.trans[static_cast<size_t>(i1) * 3 + a];
      w0[a] = p0 + frac * (p1 - p0) + rest[a];
    }
    out.root[k] = MatVec(to_camera, w0);
  }
  return out;
}

// Person `p`'s rows of the sample from a resampled motion, padded to kT
// frames by repeating the last one.
void FillPerson(const Resampled& motion, const std::vector<double>& rest,
                const std::array<double, 3>& offset, int p,
                SmplxSample* sample) {
  for (int t = 0; t < kT; ++t) {
    const int k = std::min(t, motion.frames - 1);
    float* rot = sample->rot6d.data() + t * DatasetDims::kPose + p * kJ * 6;
    for (int j = 0; j < kJ; ++j) {
      float r9[9];
      for (int i = 0; i < 9; ++i) {
        r9[i] = static_cast<float>(motion.rotations[k * kJ + j][i]);
      }
      RotmatToRot6d(r9, rot + j * 6);
    }
    float* root = sample->root.data() + (t * 2 + p) * 3;
    for (int a = 0; a < 3; ++a) {
      root[a] = static_cast<float>(motion.root[k][a] + offset[a] - rest[a]);
    }
  }
  for (int i = 0; i < kJ * 3; ++i) {
    sample->mean_pose[p * kJ * 3 + i] = static_cast<float>(rest[i]);
  }
}

SmplxFileUp UpOf(const SmplxMotionFile& file,
                 const SmplxDatasetOptions& options) {
  return file.up.value_or(options.default_up);
}

}  // namespace

SmplxTarget SmplxTargetFromManifest(const Manifest& manifest) {
  SmplxTarget target;
  target.class_names = manifest.class_names;
  target.class_num_people = manifest.class_num_people;
  target.fps = manifest.fps;
  return target;
}

absl::StatusOr<std::vector<double>> SmplxRestJoints(
    const SmplxMotionFile& file, const SmplxBodyModel* body_model) {
  if (!file.rest_joints.empty()) return file.rest_joints;
  if (body_model == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        file.source,
        ": key 'mugl_rest_joints': missing, and without --body-model the "
        "rest joints J(betas) cannot be computed from 'betas'"));
  }
  absl::StatusOr<std::vector<double>> joints =
      SmplxShapeJoints(*body_model, file.betas);
  if (!joints.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        file.source, ": key 'betas': ", joints.status().message()));
  }
  return joints;
}

absl::StatusOr<SmplxSample> ConvertSmplxSample(
    int class_id, const SmplxMotionFile& person1,
    const std::vector<double>& rest1, const SmplxMotionFile* person2,
    const std::vector<double>* rest2, std::optional<double> start_seconds,
    std::optional<double> end_seconds, const SmplxTarget& target,
    const SmplxDatasetOptions& options) {
  if (class_id < 0 ||
      class_id >= static_cast<int>(target.class_num_people.size())) {
    return absl::InvalidArgumentError(
        absl::StrCat("class ", class_id, " is out of range"));
  }
  const bool two = target.class_num_people[class_id] >= 2;
  const std::string& name = target.class_names[class_id];
  if (two && person2 == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("class '", name,
                     "' is a two-person class, but no person-2 file is "
                     "given for ",
                     person1.source));
  }
  if (!two && person2 != nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("class '", name,
                     "' is a one-person class, but a person-2 file is "
                     "given: ",
                     person2->source));
  }
  if (rest1.size() != kJ * 3 ||
      (two && (rest2 == nullptr || rest2->size() != kJ * 3))) {
    return absl::InvalidArgumentError("rest joints are not 24 x 3");
  }
  if (person1.person == 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(person1.source,
                     ": key 'mugl_metadata': the file is person 2 of its "
                     "motion but is listed as person 1"));
  }
  if (two) {
    if (person2->person == 1) {
      return absl::InvalidArgumentError(
          absl::StrCat(person2->source,
                       ": key 'mugl_metadata': the file is person 1 of "
                       "its motion but is listed as person 2"));
    }
    if (person2->fps != person1.fps) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the two people's files disagree on the frame rate: ", person1.source,
          " is ", person1.fps, " fps, ", person2->source, " is ", person2->fps,
          " fps"));
    }
    if (person2->num_frames != person1.num_frames) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the two people's files disagree on the length: ", person1.source,
          " has ", person1.num_frames, " frames, ", person2->source, " has ",
          person2->num_frames));
    }
    if (person1.camera_centre && person2->camera_centre) {
      for (int a = 0; a < 3; ++a) {
        if (std::abs((*person1.camera_centre)[a] -
                     (*person2->camera_centre)[a]) > 1e-6) {
          return absl::InvalidArgumentError(
              absl::StrCat("the two people's files disagree on mugl_metadata's "
                           "camera_centre: ",
                           person1.source, " and ", person2->source));
        }
      }
    }
  }
  MUGL_ASSIGN_OR_RETURN(
      std::vector<double> times,
      KeptTimes(person1, start_seconds, end_seconds, target.fps));
  const Resampled m1 = Resample(person1, rest1, times, UpOf(person1, options));
  // The placement: camera = M^T W0 + offset.
  std::array<double, 3> offset{};
  if (person1.camera_centre) {
    offset = *person1.camera_centre;
  } else if (two && person2->camera_centre) {
    offset = *person2->camera_centre;
  } else {
    const std::array<double, 3> place = options.place_at.value_or(
        two ? kDefaultPlaceTwoPerson : kDefaultPlaceOnePerson);
    for (int a = 0; a < 3; ++a) offset[a] = place[a] - m1.root[0][a];
  }
  SmplxSample sample;
  sample.class_id = class_id;
  sample.length = m1.frames;
  sample.rot6d.assign(kT * DatasetDims::kPose, 0.0f);
  sample.mask.assign(kT * DatasetDims::kMask, 0.0f);
  sample.root.assign(kT * 6, 0.0f);
  sample.seq.assign(kT, 0.0f);
  sample.mean_pose.assign(DatasetDims::kRestPose, 0.0f);
  FillPerson(m1, rest1, offset, 0, &sample);
  if (two) {
    const Resampled m2 =
        Resample(*person2, *rest2, times, UpOf(*person2, options));
    FillPerson(m2, *rest2, offset, 1, &sample);
  } else {
    FillPerson(m1, rest1, offset, 1, &sample);
  }
  TargetSeqCurve(sample.length, kT, options.curve, sample.seq.data());
  for (int t = 0; t < kT; ++t) {
    float* mask = sample.mask.data() + t * DatasetDims::kMask;
    const float valid = t < sample.length ? 1.0f : 0.0f;
    std::fill(mask, mask + 72, valid);
    std::fill(mask + 72, mask + 144, two ? valid : 0.0f);
  }
  return sample;
}

absl::StatusOr<SmplxDatasetParts> BuildSmplxDataset(
    const std::vector<SmplxManifestEntry>& entries,
    const std::string& manifest_name, const SmplxTarget& target,
    const SmplxBodyModel* body_model, const SmplxDatasetOptions& options) {
  if (!(options.held_out_fraction >= 0.0 && options.held_out_fraction < 1.0)) {
    return absl::InvalidArgumentError("held_out_fraction must be in [0, 1)");
  }
  if (!(target.fps > 0) ||
      target.class_names.size() != target.class_num_people.size()) {
    return absl::InvalidArgumentError("the model's classes or fps are invalid");
  }
  ClassLookup lookup(target.class_names);
  std::vector<SmplxSample> samples;
  samples.reserve(entries.size());
  for (const SmplxManifestEntry& entry : entries) {
    const std::string where = absl::StrCat(manifest_name, " line ", entry.line,
                                           " (", entry.class_text, ")");
    auto fail = [&](const absl::Status& status) {
      return absl::Status(status.code(),
                          absl::StrCat(where, ": ", status.message()));
    };
    absl::StatusOr<int> class_id = lookup.Resolve(entry.class_text, "class");
    if (!class_id.ok()) return fail(class_id.status());
    absl::StatusOr<SmplxMotionFile> p1 = ReadSmplxMotionFile(entry.person1);
    if (!p1.ok()) return fail(p1.status());
    absl::StatusOr<std::vector<double>> rest1 =
        SmplxRestJoints(*p1, body_model);
    if (!rest1.ok()) return fail(rest1.status());
    std::optional<SmplxMotionFile> p2;
    std::vector<double> rest2;
    if (!entry.person2.empty()) {
      absl::StatusOr<SmplxMotionFile> read = ReadSmplxMotionFile(entry.person2);
      if (!read.ok()) return fail(read.status());
      p2 = std::move(*read);
      absl::StatusOr<std::vector<double>> r = SmplxRestJoints(*p2, body_model);
      if (!r.ok()) return fail(r.status());
      rest2 = std::move(*r);
    }
    absl::StatusOr<SmplxSample> sample = ConvertSmplxSample(
        *class_id, *p1, *rest1, p2 ? &*p2 : nullptr, p2 ? &rest2 : nullptr,
        entry.start_seconds, entry.end_seconds, target, options);
    if (!sample.ok()) return fail(sample.status());
    samples.push_back(std::move(*sample));
  }

  // The split, per class.
  std::vector<bool> held(samples.size(), false);
  if (options.held_out_fraction > 0) {
    std::vector<std::vector<size_t>> by_class(target.class_names.size());
    for (size_t i = 0; i < samples.size(); ++i) {
      by_class[samples[i].class_id].push_back(i);
    }
    for (size_t c = 0; c < by_class.size(); ++c) {
      std::vector<size_t>& members = by_class[c];
      const int n = static_cast<int>(members.size());
      const int count =
          static_cast<int>(std::lround(options.held_out_fraction * n));
      CounterRng rng(options.seed ^ kSplitSalt, static_cast<uint64_t>(c));
      for (int i = n - 1; i > 0; --i) {
        std::swap(members[i],
                  members[rng.UniformInt(static_cast<uint32_t>(i + 1))]);
      }
      for (int i = 0; i < count; ++i) held[members[i]] = true;
    }
  }
  SmplxDatasetParts parts;
  const int64_t n_held = std::count(held.begin(), held.end(), true);
  parts.train.Resize(static_cast<int64_t>(samples.size()) - n_held);
  parts.held_out.Resize(n_held);
  int64_t next_train = 0, next_held = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    MotionDataset& d = held[i] ? parts.held_out : parts.train;
    const size_t s = static_cast<size_t>(held[i] ? next_held++ : next_train++);
    const SmplxSample& x = samples[i];
    d.labels[s] = x.class_id;
    d.lengths[s] = x.length;
    std::copy(x.rot6d.begin(), x.rot6d.end(),
              d.rot6d.begin() + s * x.rot6d.size());
    std::copy(x.mask.begin(), x.mask.end(), d.mask.begin() + s * x.mask.size());
    std::copy(x.root.begin(), x.root.end(), d.root.begin() + s * x.root.size());
    std::copy(x.seq.begin(), x.seq.end(), d.seq.begin() + s * x.seq.size());
    std::copy(x.mean_pose.begin(), x.mean_pose.end(),
              d.mean_pose.begin() + s * x.mean_pose.size());
  }
  return parts;
}

absl::StatusOr<std::vector<std::string>> WriteSmplxDataset(
    const std::string& path, const SmplxDatasetParts& parts, bool split) {
  std::vector<std::pair<std::string, const MotionDataset*>> files;
  if (split) {
    std::string stem = path;
    if (stem.size() > 3 && stem.compare(stem.size() - 3, 3, ".h5") == 0) {
      stem.resize(stem.size() - 3);
    }
    files.push_back({stem + ".train.h5", &parts.train});
    files.push_back({stem + ".heldout.h5", &parts.held_out});
  } else {
    files.push_back({path, &parts.train});
  }
  for (const auto& [name, data] : files) {
    if (data->size == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": no samples would go into this file"));
    }
    absl::Status valid = ValidateMotionDataset(*data);
    if (!valid.ok()) {
      return absl::Status(valid.code(),
                          absl::StrCat(name, ": ", valid.message()));
    }
  }
  std::vector<std::string> written;
  for (const auto& [name, data] : files) {
    absl::Status status = WriteMotionDataset(name, *data);
    if (!status.ok()) {
      for (const std::string& done : written) std::remove(done.c_str());
      return status;
    }
    written.push_back(name);
  }
  return written;
}

}  // namespace mugl
