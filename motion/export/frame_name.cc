#include "motion/export/frame_name.h"

#include "absl/strings/string_view.h"
#include "motion/motion.h"

namespace mugl {

absl::string_view CoordinateFrameName(CoordinateFrame frame) {
  switch (frame) {
    case CoordinateFrame::kCamera:
      return "camera";
    case CoordinateFrame::kYUpCentered:
      return "y_up_centered";
  }
  return "unknown";
}

absl::string_view CoordinateFrameDescription(CoordinateFrame frame) {
  switch (frame) {
    case CoordinateFrame::kCamera:
      return "NTU RGB+D camera frame: metres, x right, y down, z away from "
             "the camera";
    case CoordinateFrame::kYUpCentered:
      return "y up, right-handed: metres, x right, y up, z towards the "
             "camera; origin at person 1's root joint in frame 0";
  }
  return "unknown";
}

}  // namespace mugl
