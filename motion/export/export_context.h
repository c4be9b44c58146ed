// What the exporters need to know besides the motions themselves: class
// names, joint names, the skeleton and the model version. mugl-sample builds
// one from the checkpoint's manifest (ExportContextFromManifest); mugl-client
// builds one from the server's description of the model. Both must fill it
// the same way for the two paths to write identical files.
//
// Plain value type; functions are pure and thread-safe.
#ifndef MUGL_MOTION_EXPORT_EXPORT_CONTEXT_H_
#define MUGL_MOTION_EXPORT_EXPORT_CONTEXT_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "motion/kinematics.h"
#include "motion/manifest.h"
#include "motion/motion.h"

namespace mugl {

struct BodyShape;  // motion/body/body_shape.h

// The up axis of the SMPL-X export's world (docs/formats.md, "SMPL-X").
enum class SmplxUpAxis {
  kZ,  // AMASS's convention: z up (the y-up frame turned +90 degrees about x)
  kY,  // SMPL-X's own: the y-up person-centred frame as it is
};

struct ExportContext {
  // Indexed by Motion::class_id. A class id outside the list is written as
  // "class_<id>".
  std::vector<std::string> class_names;
  // One per skeleton joint (MuglJointNames() for MUGL).
  std::vector<std::string> joint_names;
  // The rest pose and parents in the camera frame (CoordinateFrame::kCamera),
  // as in the manifest.
  Skeleton skeleton;
  // E.g. "mugl-official-199".
  std::string model_version;
  // When set, every file stem (file_stem.h MotionFileStem): for one motion
  // that is not one clip of one class, e.g. a timeline ("timeline_seed7").
  std::string file_stem;
  // The SMPL-X export's up axis.
  SmplxUpAxis smplx_up = SmplxUpAxis::kZ;
  // The user's body (--body-model FILE, fitted to `skeleton`), or null. With
  // one, SMPL-X files carry its betas and rest joints and glTF files its
  // skinned mesh; without, zero betas with the checkpoint's rest joints, and
  // the tapered boxes. Immutable; shared by every export that uses it.
  std::shared_ptr<const BodyShape> body;
};

// The context of a checkpoint: its class names, model version and skeleton,
// and MuglJointNames(). InvalidArgument if the manifest's skeleton is not
// valid (MakeSkeleton) or has other than kMuglNumJoints joints.
absl::StatusOr<ExportContext> ExportContextFromManifest(
    const Manifest& manifest);

// InvalidArgument unless the skeleton has at least one joint, its offsets
// match its rest pose, and there is one non-empty joint name per joint, each
// unique and made of [A-Za-z0-9_] only (they go into BVH files unquoted).
absl::Status ValidateExportContext(const ExportContext& context);

// context.class_names[class_id], or "class_<id>" if there is no such entry.
std::string ClassNameOf(int class_id, const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORT_CONTEXT_H_
