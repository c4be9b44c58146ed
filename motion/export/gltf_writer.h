// The glTF 2.0 export (docs/formats.md, "glTF"): one file per motion holding
// its one or two people, written with tinygltf (.gltf: JSON with the buffer
// embedded as a base64 data URI; .glb: the binary container).
//
// Frame: the y-up centred frame (CoordinateFrame::kYUpCentered; a camera
// frame motion is converted as MotionInYUp does): metres, x right, y up, z
// towards the camera, right-handed, as glTF wants; both people in that one
// world frame.
//
// Per person p (1-based) the scene holds a node "person_<p>" (no transform)
// whose child is the root joint; the joint nodes are named
// ExportContext::joint_names, their rest translations are the y-up skeleton's
// offsets (the root's is the y-up rest root joint), their rest rotations the
// identity; a skin "person_<p>" of the joint nodes in joint order, with the
// root as its skeleton and inverse bind matrices from the rest pose; and a
// node "person_<p>_body" with mesh "person_<p>_body" (MakeBoneMesh, material
// "person_<p>" in the HTML viewer's colour of that person) skinned to it.
// One animation, named after the motion's file stem, samples every frame at
// t = frame / fps (LINEAR): per person the root joint's translation (y-up
// rest root + trajectory) and every joint's rotation (unit quaternions in
// glTF's x, y, z, w order), so that the joint nodes' world positions are the
// motion's y-up joints. The scene's extras carry the motion's metadata.
//
// With ExportContext::body (the user's SMPL-X body fitted to the skeleton),
// each person's body node carries that body's skinned mesh instead of the
// boxes (MakeBodyMesh: the shaped rest vertices flipped to y-up, its faces,
// smooth normals, JOINTS_0/WEIGHTS_0 and, past four influences,
// JOINTS_1/WEIGHTS_1), and the joints' rest translations and inverse bind
// matrices come from the body's rest joints, flipped as the checkpoint's rest
// pose is; the root joint's animated translation is still the motion's root
// joint, so the body's pelvis is where the motion's is (smplx's transl =
// motion root - body rest root). The extras name the body model file and the
// fit's residual.
//
// Used by RenderExportFiles (export_files.h). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_GLTF_WRITER_H_
#define MUGL_MOTION_EXPORT_GLTF_WRITER_H_

#include <string>

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The .gltf text of `motion`. FailedPrecondition if the motion has no
// rotations (RequireRotations); InvalidArgument if it has no frames, or from
// ValidateExportContext / ValidateMotionForExport; Internal if tinygltf
// cannot write it.
absl::StatusOr<std::string> MotionToGltf(const Motion& motion,
                                         const ExportContext& context);

// The same scene as a .glb (binary glTF) file. Errors as MotionToGltf.
absl::StatusOr<std::string> MotionToGlb(const Motion& motion,
                                        const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_GLTF_WRITER_H_
