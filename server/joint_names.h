// The names of MUGL's 24 joints in the order of every joint array (the SMPL-X
// body order). The manifest does not carry names; the generator serves only
// the published 24-joint architecture, whose order this is.
//
// Who may call it: anything that describes the skeleton to clients. Constant
// data; thread-safe.
#ifndef MUGL_SERVER_JOINT_NAMES_H_
#define MUGL_SERVER_JOINT_NAMES_H_

#include <array>

namespace mugl::server {

inline constexpr std::array<const char*, 24> kJointNames = {
    "pelvis",        "left_hip",       "right_hip",    "spine1",
    "left_knee",     "right_knee",     "spine2",       "left_ankle",
    "right_ankle",   "spine3",         "left_foot",    "right_foot",
    "neck",          "left_collar",    "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow",   "right_elbow",
    "left_wrist",    "right_wrist",    "jaw",          "left_eye"};

}  // namespace mugl::server

#endif  // MUGL_SERVER_JOINT_NAMES_H_
