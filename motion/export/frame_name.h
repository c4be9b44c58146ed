// The names the exporters write for a CoordinateFrame ("camera",
// "y_up_centered") and a one-line description of each. Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_FRAME_NAME_H_
#define MUGL_MOTION_EXPORT_FRAME_NAME_H_

#include "absl/strings/string_view.h"
#include "motion/motion.h"

namespace mugl {

// "camera" for kCamera, "y_up_centered" for kYUpCentered.
absl::string_view CoordinateFrameName(CoordinateFrame frame);

// E.g. "NTU RGB+D camera frame: metres, x right, y down, z away from the
// camera".
absl::string_view CoordinateFrameDescription(CoordinateFrame frame);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_FRAME_NAME_H_
