// One AMASS-style SMPL-X motion file (.npz), read and checked for
// mugl-dataset: the axis-angle parameters of the 24 joints MUGL models, the
// translation, the shape and frame rate, and what our own files
// (mugl.smplx.v1, docs/formats.md "SMPL-X") add: the rest joints, the up
// axis and the camera centre. Nothing is converted here (see
// train/smplx_dataset.h); every value is checked.
//
// Keys: poses (T, P) axis-angle, P >= 66 and a multiple of 3: root (0:3),
// body joints 1..21 (3:66), then for SMPL-X jaw = joint 22 (66:69) and
// left_eye = joint 23 (69:72); for SMPL and SMPL-H files
// (surface_model_type "smpl"/"smplh", or P = 156) and for P = 66, jaw and
// eye are the identity. trans (T, 3); betas (n,) or (1, n); the frame rate
// mocap_frame_rate, or mocap_framerate / mocframerate as other AMASS
// releases call it (the first present, in that order);
// optional mugl_rest_joints (24, 3), mugl_metadata (JSON text:
// schema "mugl.smplx.v1", up "z"/"y", fps, num_frames, person,
// camera_centre [x, y, z]) and mocap_time_length (seconds). Other keys
// (hands, expression, gender...) are ignored.
//
// Input is treated as hostile (the fuzz target feeds it arbitrary bytes).
// Callers: train/smplx_dataset.cc, the fuzz target, tests. Pure functions,
// thread-safe, never throw.
#ifndef MUGL_TRAIN_SMPLX_MOTION_FILE_H_
#define MUGL_TRAIN_SMPLX_MOTION_FILE_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// The up axis of a file's world W.
enum class SmplxFileUp {
  kZ,  // AMASS: z up
  kY,  // SMPL-X's own: y up
};

// The joints of a file MUGL uses (root, 21 body joints, jaw, left eye).
inline constexpr int kSmplxFileJoints = 24;
// The most frames one file may hold (an hour at 120 fps), and the highest
// frame rate accepted.
inline constexpr int kSmplxFileMaxFrames = 432000;
inline constexpr double kSmplxFileMaxFps = 1000.0;

struct SmplxMotionFile {
  std::string source;  // the path (or name) in messages
  int num_frames = 0;  // T >= 1
  double fps = 0;      // mocap_frame_rate, in (0, kSmplxFileMaxFps]
  // T x 24 x 3 axis-angle vectors (joints 22, 23 zero when the file has
  // none).
  std::vector<double> pose;
  std::vector<double> trans;  // T x 3, metres, in W
  std::vector<double> betas;  // possibly empty
  // mugl_rest_joints (24 x 3, SMPL-X's canonical frame), or empty.
  std::vector<double> rest_joints;
  // From mugl_metadata, when the file has it.
  std::optional<SmplxFileUp> up;
  std::optional<std::array<double, 3>> camera_centre;
  int person = 0;  // 1 or 2, 0 if not stated
};

// Parses the bytes of a .npz file. `source` names it in messages.
// InvalidArgument "<source>: key '<key>': <problem>" for: a missing key
// (poses, trans, the frame rate), a wrong rank or shape (poses narrower
// than 66 or not a multiple of 3, trans not (T, 3), rest joints not
// (24, 3)), T of 0 or beyond kSmplxFileMaxFrames, keys disagreeing on T, a
// non-numeric dtype, NaN or infinity (naming the frame), a frame rate not
// in (0, kSmplxFileMaxFps], metadata that is not a JSON object or states
// another schema, up axis, frame rate or frame count than the file's, a
// camera_centre that is not three finite numbers, and a mocap_time_length
// more than one frame away from T / fps. The archive's own errors
// (ParseNpz) pass through.
absl::StatusOr<SmplxMotionFile> ParseSmplxMotionFile(absl::string_view bytes,
                                                     absl::string_view source);

// Reads the file (NotFound if missing, InvalidArgument if not a regular
// file) and parses it.
absl::StatusOr<SmplxMotionFile> ReadSmplxMotionFile(const std::string& path);

}  // namespace mugl

#endif  // MUGL_TRAIN_SMPLX_MOTION_FILE_H_
