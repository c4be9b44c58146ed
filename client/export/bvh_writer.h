// The BVH export (docs/formats.md): one file per person of a motion, y up,
// metres, at the motion's frame rate.
//
// Hierarchy: the context's joint tree (names from ExportContext::joint_names)
// with offsets from the rest pose turned y-up (FlipSkeletonYUp). The root has
// OFFSET 0 0 0 and channels "Xposition Yposition Zposition Zrotation
// Xrotation Yrotation" holding its absolute position (rest root + trajectory,
// y-up); every other joint has "Zrotation Xrotation Yrotation". Rotations
// are the motion's local rotations as Euler angles R = Rz Rx Ry, in degrees.
// Leaf joints end in an End Site half their own bone's length further on.
// Two-person motions give two files, "<stem>_p1.bvh" and "<stem>_p2.bvh",
// both in the same world frame; one-person motions give "<stem>.bvh".
//
// Used by ExportMotions (exporter.h). Pure; thread-safe.
#ifndef MUGL_CLIENT_EXPORT_BVH_WRITER_H_
#define MUGL_CLIENT_EXPORT_BVH_WRITER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/export/export_context.h"
#include "model/motion.h"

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

#endif  // MUGL_CLIENT_EXPORT_BVH_WRITER_H_
