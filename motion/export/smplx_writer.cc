#include "motion/export/smplx_writer.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "motion/body/body_shape.h"
#include "motion/export/export_context.h"
#include "motion/export/file_stem.h"
#include "motion/export/json_writer.h"
#include "motion/export/motion_check.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/npy.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

constexpr int kSmplxJoints = 55;
// Where the model's joints go in the 165-vector: joints 0..21 are SMPL-X's
// 0..21 (root, 21 body joints), 22 the jaw, 23 the left eye; SMPL-X's 24
// (right eye) and 25..54 (hands) stay zero.
static_assert(kMuglNumJoints == 24, "the SMPL-X mapping assumes 24 joints");

// Hamilton product a * b of (w, x, y, z) quaternions.
void QuatMul(const double* a, const double* b, double* out) {
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// Axis-angle (angle in [0, pi] times the unit axis) of a quaternion, which
// need not be exactly unit.
void QuatToAxisAngle(const double* q_in, double* aa) {
  double q[4] = {q_in[0], q_in[1], q_in[2], q_in[3]};
  if (q[0] < 0) {
    for (double& c : q) c = -c;
  }
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (s < 1e-12) {
    // angle ~ 2 s / w: the axis scaled by the angle is 2 v / w.
    const double k = q[0] > 0 ? 2.0 / q[0] : 0.0;
    for (int i = 0; i < 3; ++i) aa[i] = k * q[i + 1];
    return;
  }
  const double angle = 2.0 * std::atan2(s, q[0]);
  for (int i = 0; i < 3; ++i) aa[i] = q[i + 1] / s * angle;
}

// The world's rotation of the y-up frame: identity (y up) or +90 degrees
// about x (z up), as a quaternion, times F = 180 degrees about x (the
// camera -> y-up turn), so that root_orient = this * R_0(camera).
void CameraToWorldQuat(SmplxUpAxis up, double* q) {
  if (up == SmplxUpAxis::kY) {
    q[0] = 0, q[1] = 1, q[2] = 0, q[3] = 0;  // F
  } else {
    const double h = std::sqrt(0.5);  // A F = -90 degrees about x
    q[0] = h, q[1] = -h, q[2] = 0, q[3] = 0;
  }
}

// A y-up point in the world: as it is, or (x, y, z) -> (x, -z, y) for z up.
void YUpToWorld(SmplxUpAxis up, const double* p, double* w) {
  if (up == SmplxUpAxis::kY) {
    w[0] = p[0], w[1] = p[1], w[2] = p[2];
  } else {
    w[0] = p[0], w[1] = -p[2], w[2] = p[1];
  }
}

template <typename T>
std::string Serialize(const char* dtype, const std::vector<int64_t>& shape,
                      const T* values, size_t count) {
  return SerializeNpy(dtype, shape, values, count * sizeof(T));
}

// Columns [begin, begin + width) of a T x 165 matrix.
std::vector<double> Columns(const std::vector<double>& poses, int frames,
                            int begin, int width) {
  std::vector<double> out(static_cast<size_t>(frames) * width);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < width; ++k) {
      out[static_cast<size_t>(t) * width + k] =
          poses[static_cast<size_t>(t) * kSmplxPoseSize + begin + k];
    }
  }
  return out;
}

}  // namespace

absl::StatusOr<SmplxParams> MotionToSmplxParams(const Motion& motion,
                                                const ExportContext& context,
                                                int person) {
  MUGL_RETURN_IF_ERROR(ValidateExportContext(context));
  MUGL_RETURN_IF_ERROR(ValidateMotionForExport(motion, context));
  MUGL_RETURN_IF_ERROR(RequireRotations(motion, "SMPL-X"));
  const int joints = context.skeleton.num_joints();
  if (joints != kMuglNumJoints) {
    return absl::InvalidArgumentError(absl::StrCat(
        "SMPL-X export: the skeleton has ", joints,
        " joints; SMPL-X parameters need MUGL's ", kMuglNumJoints));
  }
  if (person < 0 || person >= motion.num_people) {
    return absl::InvalidArgumentError(
        absl::StrCat("SMPL-X export: motion ", motion.index, " has ",
                     motion.num_people, " people; no person ", person + 1));
  }
  const bool yup = motion.frame == CoordinateFrame::kYUpCentered;
  const int frames = motion.num_frames;
  const int people = motion.num_people;

  SmplxParams params;
  params.num_frames = frames;
  params.fps = motion.fps;
  if (context.body != nullptr) {
    params.betas = context.body->betas;
    params.rest_joints = context.body->rest_joints;
  } else {
    params.betas.assign(kSmplxDefaultNumBetas, 0.0);
    params.rest_joints.assign(context.skeleton.rest_pose.begin(),
                              context.skeleton.rest_pose.end());
  }
  if (params.rest_joints.size() != static_cast<size_t>(kMuglNumJoints) * 3) {
    return absl::InvalidArgumentError(
        "SMPL-X export: the body shape's rest joints are not 24 x 3");
  }

  // The y-up centre: person 1's root joint in frame 0 (camera frame).
  double centre_cam[3] = {0, 0, 0};
  if (!yup && frames > 0) {
    for (int k = 0; k < 3; ++k) centre_cam[k] = motion.joints[k];
    params.has_camera_centre = true;
    for (int k = 0; k < 3; ++k) params.camera_centre[k] = centre_cam[k];
  }
  double to_world[4];
  CameraToWorldQuat(context.smplx_up, to_world);

  params.poses.assign(static_cast<size_t>(frames) * kSmplxPoseSize, 0.0);
  params.trans.assign(static_cast<size_t>(frames) * 3, 0.0);
  for (int t = 0; t < frames; ++t) {
    const size_t base = (static_cast<size_t>(t) * people + person) * joints;
    double* pose = &params.poses[static_cast<size_t>(t) * kSmplxPoseSize];
    for (int j = 0; j < joints; ++j) {
      const float* qf = &motion.rotations[(base + j) * 4];
      // Camera-frame local rotation: a y-up motion's are F R F^T, which
      // negates y and z.
      double q[4] = {qf[0], qf[1], yup ? -qf[2] : qf[2], yup ? -qf[3] : qf[3]};
      if (j == 0) {
        double root[4];
        QuatMul(to_world, q, root);
        for (int k = 0; k < 4; ++k) q[k] = root[k];
      }
      QuatToAxisAngle(q, pose + j * 3);
    }
    // The root joint in the y-up frame, then in the world.
    const float* root = &motion.joints[base * 3];
    double p[3];
    if (yup) {
      for (int k = 0; k < 3; ++k) p[k] = root[k];
    } else {
      p[0] = root[0] - centre_cam[0];
      p[1] = -(root[1] - centre_cam[1]);
      p[2] = -(root[2] - centre_cam[2]);
    }
    double w[3];
    YUpToWorld(context.smplx_up, p, w);
    for (int k = 0; k < 3; ++k) {
      params.trans[static_cast<size_t>(t) * 3 + k] =
          w[k] - params.rest_joints[k];
    }
  }
  static_assert(kSmplxJoints * 3 == kSmplxPoseSize, "");
  return params;
}

std::vector<std::string> SmplxFileNames(const Motion& motion,
                                        const ExportContext& context) {
  const std::string stem = MotionFileStem(motion, context);
  if (motion.num_people <= 1) return {stem + ".npz"};
  std::vector<std::string> names;
  for (int p = 0; p < motion.num_people; ++p) {
    names.push_back(absl::StrCat(stem, "_p", p + 1, ".npz"));
  }
  return names;
}

absl::StatusOr<std::string> MotionToSmplxNpz(const Motion& motion,
                                             const ExportContext& context,
                                             int person) {
  MUGL_ASSIGN_OR_RETURN(SmplxParams params,
                        MotionToSmplxParams(motion, context, person));
  const int64_t frames = params.num_frames;
  const int64_t num_betas = static_cast<int64_t>(params.betas.size());

  MotionJson meta = MotionJson::object();
  meta["schema"] = kSmplxSchema;
  meta["model_version"] = context.model_version;
  meta["class_id"] = motion.class_id;
  meta["class_name"] = ClassNameOf(motion.class_id, context);
  meta["seed"] = motion.seed;
  meta["index"] = motion.index;
  meta["person"] = person + 1;
  meta["num_people"] = motion.num_people;
  meta["num_frames"] = motion.num_frames;
  meta["fps"] = motion.fps;
  meta["upsampled"] = motion.upsampled;
  meta["up"] = context.smplx_up == SmplxUpAxis::kZ ? "z" : "y";
  meta["origin"] =
      context.smplx_up == SmplxUpAxis::kZ
          ? "z up, metres (AMASS): the y-up frame turned +90 degrees about "
            "x, (x, y, z) -> (x, -z, y); origin at person 1's root joint in "
            "frame 0"
          : "y up, metres (SMPL-X): x right, y up, z towards the camera; "
            "origin at person 1's root joint in frame 0";
  if (params.has_camera_centre) {
    meta["camera_centre"] = {params.camera_centre[0], params.camera_centre[1],
                             params.camera_centre[2]};
  } else {
    meta["camera_centre"] = nullptr;
  }
  meta["units"] = "metres, radians (axis-angle)";
  meta["joint_names"] = context.joint_names;
  // SMPL-X's joints 24..54, which the model has no rotation for.
  MotionJson identity = MotionJson::array({"right_eye"});
  for (const char* side : {"left", "right"}) {
    for (const char* finger : {"index", "middle", "pinky", "ring", "thumb"}) {
      for (int k = 1; k <= 3; ++k) {
        identity.push_back(absl::StrCat(side, "_", finger, k));
      }
    }
  }
  meta["identity_joints"] = std::move(identity);
  meta["identity_note"] =
      "the model has no rotation for these joints: their poses entries are "
      "zero (the identity; flat hands with the smplx package's "
      "flat_hand_mean=True)";
  const BodyShape* body = context.body.get();
  meta["betas_fitted"] = body != nullptr;
  if (body != nullptr) {
    meta["body_model"] = body->model_source;
    meta["fit_rms_m"] = body->fit_rms_m;
    meta["fit_max_m"] = body->fit_max_m;
  } else {
    meta["body_model"] = nullptr;
  }
  const std::string meta_text =
      meta.dump(-1, ' ', false, MotionJson::error_handler_t::replace);

  const double frame_rate = params.fps;
  const double time_length = frames / params.fps;
  std::vector<std::pair<std::string, std::string>> entries;
  entries.emplace_back(
      "poses", Serialize("<f8", {frames, kSmplxPoseSize}, params.poses.data(),
                         params.poses.size()));
  const struct {
    const char* name;
    int begin, width;
  } parts[] = {{"root_orient", 0, 3},
               {"pose_body", 3, 63},
               {"pose_jaw", 66, 3},
               {"pose_eye", 69, 6},
               {"pose_hand", 75, 90}};
  for (const auto& part : parts) {
    const std::vector<double> cols =
        Columns(params.poses, params.num_frames, part.begin, part.width);
    entries.emplace_back(part.name, Serialize("<f8", {frames, part.width},
                                              cols.data(), cols.size()));
  }
  entries.emplace_back(
      "trans",
      Serialize("<f8", {frames, 3}, params.trans.data(), params.trans.size()));
  entries.emplace_back(
      "betas",
      Serialize("<f8", {num_betas}, params.betas.data(), params.betas.size()));
  entries.emplace_back("num_betas", Serialize("<i8", {}, &num_betas, 1));
  entries.emplace_back("gender", SerializeNpyUnicodeScalar("neutral"));
  entries.emplace_back("surface_model_type",
                       SerializeNpyUnicodeScalar("smplx"));
  entries.emplace_back("mocap_frame_rate",
                       Serialize("<f8", {}, &frame_rate, 1));
  // SMPL+H-era readers (aitviewer's from_amass) want this spelling.
  entries.emplace_back("mocap_framerate", Serialize("<f8", {}, &frame_rate, 1));
  entries.emplace_back("mocap_time_length",
                       Serialize("<f8", {}, &time_length, 1));
  entries.emplace_back(
      "mugl_rest_joints",
      Serialize("<f8", {kMuglNumJoints, 3}, params.rest_joints.data(),
                params.rest_joints.size()));
  entries.emplace_back("mugl_metadata", SerializeNpyUnicodeScalar(meta_text));
  for (const auto& [name, bytes] : entries) {
    if (bytes.empty()) {
      return absl::InternalError(
          absl::StrCat("SMPL-X export: could not serialise ", name));
    }
  }
  return SerializeNpz(entries);
}

}  // namespace mugl
