// The NPY export: one uncompressed .npz archive (numpy.load reads it) holding
// every motion of a request, schema "mugl.npz.v1" (docs/formats.md):
//   metadata                 uint8 (bytes,)  UTF-8 JSON: schema, model
//                                            version, frame, joint and class
//                                            names, one entry per motion
//   parents                  int32 (J,)
//   rest_pose                float32 (J, 3), in the motions' frame
//   class_id, num_people, num_frames  int32 (N,)
//   seed uint64 (N,), index int64 (N,), fps float32 (N,)
//   motion_<i>_joints        float32 (frames, people, J, 3)
//   motion_<i>_trajectory    float32 (frames, people, 3)
//   motion_<i>_rotations     float32 (frames, people, J, 4), w x y z; only
//                            for motions that have rotations
// where <i> is the motion's position in the archive, 4 digits (0000, 0001...),
// not its Motion::index (which is in `index`).
//
// Used by RenderExportFiles (export_files.h). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_NPZ_WRITER_H_
#define MUGL_MOTION_EXPORT_NPZ_WRITER_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The value of the metadata's "schema" key.
inline constexpr char kMotionNpzSchema[] = "mugl.npz.v1";

// The archive's entries (name without ".npy", .npy bytes) in the order above:
// metadata, parents, rest_pose, the per-motion vectors, then each motion's
// arrays. InvalidArgument if the motions are not all in the same frame, or
// from ValidateExportContext / ValidateMotionForExport.
absl::StatusOr<std::vector<std::pair<std::string, std::string>>>
MotionsToNpzEntries(absl::Span<const Motion> motions,
                    const ExportContext& context);

// The .npz archive of MotionsToNpzEntries(...), as bytes (SerializeNpz).
absl::StatusOr<std::string> SerializeMotionsNpz(
    absl::Span<const Motion> motions, const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_NPZ_WRITER_H_
