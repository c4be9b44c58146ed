// The composer's geometry (timeline_geometry.h) and seam blend
// (timeline_blend.h).
#include "motion/timeline/timeline_blend.h"

#include <cmath>

#include "gtest/gtest.h"
#include "motion/timeline/timeline_geometry.h"

namespace mugl {
namespace {

TEST(TimelineBlendTest, QuinticMeetsItsBoundaryConditions) {
  const float x0 = 0.3f, v0 = -0.05f, T = 6;
  EXPECT_FLOAT_EQ(InertializedOffset(x0, v0, 0, T), x0);
  const float h = 1e-2f;
  EXPECT_NEAR((InertializedOffset(x0, v0, h, T) - x0) / h, v0, 1e-2f);
  EXPECT_NEAR(InertializedOffset(x0, v0, T - 1e-3f, T), 0.0f, 1e-5f);
  EXPECT_EQ(InertializedOffset(x0, v0, T, T), 0.0f);
  EXPECT_EQ(InertializedOffset(x0, v0, 100, T), 0.0f);
}

TEST(TimelineBlendTest, SeamContinuesThePreviousVelocity) {
  // One joint turning about z at 0.1 rad a frame, then a clip that starts
  // elsewhere, still; translations likewise.
  float a0[4], a1[4], b[4];
  const float w0[3] = {0, 0, 0.5f}, w1[3] = {0, 0, 0.6f}, wb[3] = {0.2f, 0, 0};
  QuatExp(w0, a0);
  QuatExp(w1, a1);
  QuatExp(wb, b);
  const float t0[3] = {0, 0, 0}, t1[3] = {0.05f, 0, 0}, tb[3] = {1, 0, 0};
  SeamOffset o =
      ComputeSeamOffset(1, a0, a1, t0, t1, b, b, tb, tb, true, true, 6, 6);
  float q[4] = {b[0], b[1], b[2], b[3]}, t[3] = {tb[0], tb[1], tb[2]};
  ApplySeamOffset(o, 0, q, t);
  // Frame 0 of the clip = the previous motion extrapolated by one step.
  float v[3];
  QuatLog(q, v);
  EXPECT_NEAR(v[0], 0, 1e-5f);
  EXPECT_NEAR(v[2], 0.7f, 1e-5f);
  EXPECT_NEAR(t[0], 0.1f, 1e-6f);
  // Past the window the clip is itself.
  float q6[4] = {b[0], b[1], b[2], b[3]}, t6[3] = {tb[0], tb[1], tb[2]};
  EXPECT_FALSE(SeamOffsetActive(o, 6));
  ApplySeamOffset(o, 6, q6, t6);
  EXPECT_FLOAT_EQ(q6[0], b[0]);
  EXPECT_FLOAT_EQ(t6[0], 1.0f);
}

TEST(TimelineGeometryTest, LogExpAndYaw) {
  const float v[3] = {0.3f, -0.2f, 1.1f};
  float q[4], back[3];
  QuatExp(v, q);
  QuatLog(q, back);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], v[k], 1e-5f);
  EXPECT_NEAR(WrapAngle(3.5f), 3.5f - 2 * 3.14159265f, 1e-5f);
  EXPECT_NEAR(WrapAngle(-3.5f), 2 * 3.14159265f - 3.5f, 1e-5f);
}

TEST(TimelineGeometryTest, PlacementTurnsHeadingByMinusYaw) {
  // Hips along (1, 0, 1)/sqrt(2): heading pi/4.
  float joints[9] = {0, 0, 0, 0.1f, 0, 0.1f, -0.1f, 0, -0.1f};
  EXPECT_NEAR(HeadingOfJoints(joints), 0.785398f, 1e-5f);
  Placement p;
  p.yaw = 0.5f;
  p.shift[1] = 2;
  float placed[9];
  for (int j = 0; j < 3; ++j) PlacePoint(p, joints + 3 * j, placed + 3 * j);
  EXPECT_NEAR(HeadingOfJoints(placed), 0.785398f - 0.5f, 1e-5f);
  EXPECT_NEAR(placed[1], 2.0f, 1e-6f);
  // The root rotation turns the same way as the points.
  float q[4] = {1, 0, 0, 0}, r[4];
  PlaceRootRotation(p, q, r);
  float x[3] = {1, 0, 0}, y[3];
  Placement turn_only;
  turn_only.yaw = 0.5f;
  PlacePoint(turn_only, x, y);
  // Rotating x by the quaternion r: r (0, x) r^-1.
  float xq[4] = {0, 1, 0, 0}, tmp[4], rc[4], out[4];
  QuatMul(r, xq, tmp);
  QuatConj(r, rc);
  QuatMul(tmp, rc, out);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[1 + k], y[k], 1e-6f);
}

}  // namespace
}  // namespace mugl
