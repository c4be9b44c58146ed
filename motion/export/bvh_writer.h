// The BVH export (docs/formats.md): one file per person of a motion, y up,
// metres, at the motion's frame rate.
//
// Hierarchy: the context's joint tree (names from ExportContext::joint_names)
// with OFFSETs from the rest pose as it is given (for MUGL, SMPL-X's
// canonical T-pose, which is y-up and faces +z), so that the file's rest pose
// stands upright. The root has OFFSET 0 0 0 and channels "Xposition
// Yposition Zposition Zrotation Xrotation Yrotation" holding its absolute
// y-up position (rest root + trajectory); every other joint has "Zrotation
// Xrotation Yrotation". Rotations are Euler angles R = Rz Rx Ry in degrees:
// with F = diag(1, -1, -1) and R_j the y-up local rotations, the root's is
// R_0 F and every other joint's F R_j F (the camera-frame local rotation), so
// that forward kinematics of the file gives the motion's y-up joints
// (docs/formats.md).
// Leaf joints end in an End Site half their own bone's length further on.
// Two-person motions give two files, "<stem>_p1.bvh" and "<stem>_p2.bvh",
// both in the same world frame; one-person motions give "<stem>.bvh".
//
// Used by ExportMotions (exporter.h). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_BVH_WRITER_H_
#define MUGL_MOTION_EXPORT_BVH_WRITER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The BVH text of person `person` (0-based) of `motion` (converted to y-up if
// it is in the camera frame). FailedPrecondition if the motion has no
// rotations (generate it with OutputOptions::include_rotations);
// InvalidArgument if `person` is out of range, or from
// ValidateExportContext / ValidateMotionForExport.
absl::StatusOr<std::string> MotionToBvh(const Motion& motion,
                                        const ExportContext& context,
                                        int person);

// The file names (without folder) of the motion's BVH files, one per person
// in order: "<MotionFileStem>.bvh", or "<stem>_p1.bvh", "<stem>_p2.bvh"...
std::vector<std::string> BvhFileNames(const Motion& motion,
                                      const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_BVH_WRITER_H_
