#include "client/export/joint_names.h"

#include <string>
#include <vector>

namespace mugl {

const std::vector<std::string>& MuglJointNames() {
  static const std::vector<std::string>* const kNames =
      new std::vector<std::string>{
          "pelvis",        "left_hip",       "right_hip",    "spine1",
          "left_knee",     "right_knee",     "spine2",       "left_ankle",
          "right_ankle",   "spine3",         "left_foot",    "right_foot",
          "neck",          "left_collar",    "right_collar", "head",
          "left_shoulder", "right_shoulder", "left_elbow",   "right_elbow",
          "left_wrist",    "right_wrist",    "jaw",          "left_eye"};
  return *kNames;
}

}  // namespace mugl
