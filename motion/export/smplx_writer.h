// The SMPL-X export (docs/formats.md, "SMPL-X"): each person of a motion as
// SMPL-X body parameters in AMASS's .npz layout (schema "mugl.smplx.v1"), exact
// by construction: forward kinematics of the axis-angle parameters on the rest
// joints the file names (mugl_rest_joints), plus `trans` as the smplx package
// applies `transl`, gives the motion's joints in the file's world.
//
// World: the motion's y-up person-centred frame (motion/frame.h), turned +90
// degrees about x for z-up files (AMASS: (x, y, z) -> (x, -z, y)), or as it is
// for y-up files (SMPL-X's own axes); ExportContext::smplx_up chooses.
// Rotations: the joints' local rotations relative to the rest joints in
// SMPL-X's own orientation (the checkpoint's skeleton is an SMPL-X skeleton:
// y up, facing +z), so only the root's changes with the world. Joints the
// model has no rotation for (right eye, the 30 hand joints) are the identity.
// With ExportContext::body the files carry its fitted betas and rest joints,
// and `trans` puts that body's root joint on the motion's; without one, zero
// betas (10) and the checkpoint's rest joints.
//
// Used by RenderExportFiles (export_files.h) and by tests and tools that want
// the parameters themselves. Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_SMPLX_WRITER_H_
#define MUGL_MOTION_EXPORT_SMPLX_WRITER_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The value of mugl_metadata's "schema" key.
inline constexpr char kSmplxSchema[] = "mugl.smplx.v1";
// SMPL-X's pose vector: 55 joints x 3.
inline constexpr int kSmplxPoseSize = 165;
// The betas written without a body model.
inline constexpr int kSmplxDefaultNumBetas = 10;

// One person's parameters, float64 as AMASS stores them, frame-major.
struct SmplxParams {
  int num_frames = 0;
  double fps = 0;
  std::vector<double> poses;        // T * 165 axis-angle
  std::vector<double> trans;        // T * 3
  std::vector<double> betas;        // num_betas
  std::vector<double> rest_joints;  // 24 * 3, SMPL-X's own orientation
  // Person 1's root joint in frame 0 in the model's camera frame, so that a
  // camera-frame point is F * (y-up point) + camera_centre; only known for
  // motions given in the camera frame (a y-up motion has lost it).
  bool has_camera_centre = false;
  double camera_centre[3] = {0, 0, 0};
};

// The parameters of person `person` (0-based) of `motion`. FailedPrecondition
// without rotations (RequireRotations); InvalidArgument for a bad person
// index, or from ValidateExportContext / ValidateMotionForExport; also if the
// skeleton is not MUGL's 24 joints.
absl::StatusOr<SmplxParams> MotionToSmplxParams(const Motion& motion,
                                                const ExportContext& context,
                                                int person);

// The file names of `motion`'s SMPL-X files, as BVH names them: "<stem>.npz"
// for one person, "<stem>_p1.npz" and "<stem>_p2.npz" for two.
std::vector<std::string> SmplxFileNames(const Motion& motion,
                                        const ExportContext& context);

// The .npz bytes of person `person`'s file. Errors as MotionToSmplxParams.
absl::StatusOr<std::string> MotionToSmplxNpz(const Motion& motion,
                                             const ExportContext& context,
                                             int person);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_SMPLX_WRITER_H_
