// Plain C++ types that describe generated motions and how they are asked for.
// Shared by the generator, the exporters, the tools and the server (which must
// not see LibTorch types). Value types; not synchronised.
#ifndef MUGL_MOTION_MOTION_H_
#define MUGL_MOTION_MOTION_H_

#include <cstdint>
#include <string>
#include <vector>

namespace mugl {

// Coordinate frame of every position and rotation in a Motion.
enum class CoordinateFrame {
  // The model's own frame as published: NTU RGB+D camera coordinates, metres,
  // x right, y down, z away from the camera.
  kCamera,
  // y up, right-handed (x right, y up, z towards the camera: the camera frame
  // turned 180 degrees about x), with the origin at person 1's root position
  // in the first frame.
  kYUpCentered,
};

// How a motion is rendered from the network's output.
struct OutputOptions {
  CoordinateFrame frame = CoordinateFrame::kCamera;
  // 4x temporal upsampling: a motion of L native frames becomes 4 (L - 1) + 1
  // frames at 4x the frame rate; rotations are interpolated by quaternion
  // slerp, trajectories by a cubic Catmull-Rom spline, and joint positions are
  // recomputed by forward kinematics so bone lengths stay exact.
  bool upsample = false;
  // Whether Motion::rotations is filled.
  bool include_rotations = true;
};

// One motion to generate: everything that determines it.
struct MotionSpec {
  int class_id = 0;   // 0 .. num_classes-1
  int viewpoint = 0;  // camera 0 .. num_viewpoints-1
  uint64_t seed = 0;  // request seed
  int64_t index = 0;  // index of the motion within its request
  OutputOptions options;
};

// A generated motion. Arrays are frame-major, C order.
struct Motion {
  int64_t index = 0;
  uint64_t seed = 0;
  int class_id = 0;
  int num_people = 1;  // 1 or 2 (the class's number of people)
  int num_frames = 0;  // valid frames (the length from the length curve)
  float fps = 0;       // frames per second of this motion's frames
  CoordinateFrame frame = CoordinateFrame::kCamera;
  int viewpoint = 0;       // the camera asked for (MotionSpec::viewpoint)
  bool upsampled = false;  // whether OutputOptions::upsample made it
  // num_frames x num_people x num_joints x 3, metres.
  std::vector<float> joints;
  // num_frames x num_people x 3, metres: the global translation of each
  // person's skeleton (its root joint sits at rest_pose[0] + translation).
  std::vector<float> trajectory;
  // num_frames x num_people x num_joints x 4: each joint's rotation relative
  // to its parent (the root's relative to the frame), unit quaternions
  // (w, x, y, z). Empty unless OutputOptions::include_rotations.
  std::vector<float> rotations;
};

}  // namespace mugl

#endif  // MUGL_MOTION_MOTION_H_
