// The names of the MUGL skeleton's 24 joints (motion/kinematics.h
// kMuglJointNames, beside kMuglParents) as strings, the way the exporters
// write them into JSON, .npz, BVH and HTML files.
//
// Any code may call this; the list is built once and is immutable, so it is
// thread-safe.
#ifndef MUGL_MOTION_EXPORT_JOINT_NAMES_H_
#define MUGL_MOTION_EXPORT_JOINT_NAMES_H_

#include <string>
#include <vector>

namespace mugl {

// pelvis, left_hip, right_hip, spine1, ..., jaw, left_eye (kMuglNumJoints).
const std::vector<std::string>& MuglJointNames();

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_JOINT_NAMES_H_
