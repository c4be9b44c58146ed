// Inertialization of a seam (Bollo, "Inertialization: high-performance
// animation transitions in Gears of War", GDC 2018): when a clip follows the
// composed frames, the difference between where the composed motion was
// going (its last frame extrapolated by its last velocity) and where the clip
// starts, and the difference of their velocities, become an offset added to
// the clip that decays to zero over a window by a quintic with zero
// acceleration at the seam and zero offset, velocity and acceleration at the
// window's end. The first frame of the clip then continues the previous
// motion's velocity exactly, and the clip is its own self after the window.
//
// Offsets are rotation vectors per joint (joint rotations, left-multiplied:
// q' = exp(o) q) and a 3-vector for the person's translation. Joints are not
// blended: they are recomputed by forward kinematics, so bones keep their
// lengths.
//
// Callers: timeline_track.cc (and tests). Pure functions; thread-safe.
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_BLEND_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_BLEND_H_

#include <vector>

namespace mugl {

// The quintic offset at frame t (0 <= t) of a window of `window` frames with
// initial value x0 and initial velocity v0 (per frame); 0 from t >= window.
float InertializedOffset(float x0, float v0, float t, float window);

// One person's offsets at one seam.
struct SeamOffset {
  int num_joints = 0;
  std::vector<float> rotation_x0, rotation_v0;  // num_joints x 3
  float translation_x0[3] = {0, 0, 0};
  float translation_v0[3] = {0, 0, 0};
  float rotation_window = 0;     // frames
  float translation_window = 0;  // frames
};

// The offsets between the composed frames' last two frames (prev_*: index 0
// the one before last, 1 the last; rotations J x 4 local quaternions,
// translations 3) and the clip's first two frames (next_*, already placed).
// With `have_previous_velocity` false (only one composed frame, or a clip of
// one frame) the velocity terms are 0 and the extrapolation is the last
// frame itself.
SeamOffset ComputeSeamOffset(int num_joints, const float* prev_rot0,
                             const float* prev_rot1, const float* prev_trans0,
                             const float* prev_trans1, const float* next_rot0,
                             const float* next_rot1, const float* next_trans0,
                             const float* next_trans1,
                             bool have_previous_velocity,
                             bool have_next_velocity, float rotation_window,
                             float translation_window);

// Applies the offsets at clip frame k to that frame's rotations (J x 4, in
// place) and translation (3, in place).
void ApplySeamOffset(const SeamOffset& offset, int k, float* rotations,
                     float* translation);

// Whether frame k is still inside either window.
bool SeamOffsetActive(const SeamOffset& offset, int k);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_BLEND_H_
