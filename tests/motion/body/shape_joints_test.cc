// J(betas) of a small synthetic SMPL-X-shaped model against the formula
// computed by hand, the shape-column rule, and the refusals.
#include "motion/body/shape_joints.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace mugl {
namespace {

using ::testing::HasSubstr;

// V = 4 vertices, S shape columns; joint j regresses vertex j % 4 with 0.5
// and vertex (j + 1) % 4 with 0.5.
SmplxBodyModel TinyModel(int shape_dirs) {
  SmplxBodyModel m;
  m.source = "tiny.npz";
  m.num_vertices = 4;
  m.num_shape_dirs = shape_dirs;
  for (int i = 0; i < 12; ++i) m.v_template.push_back(0.1 * i);
  for (int k = 0; k < 12; ++k) {
    for (int s = 0; s < shape_dirs; ++s) {
      m.shapedirs.push_back(0.01 * (k + 1) * (s + 1));
    }
  }
  m.j_regressor.assign(55 * 4, 0.0);
  for (int j = 0; j < 55; ++j) {
    m.j_regressor[j * 4 + j % 4] += 0.5;
    m.j_regressor[j * 4 + (j + 1) % 4] += 0.5;
  }
  return m;
}

TEST(ShapeJointsTest, IsTheRegressorOfTheShapedTemplate) {
  const SmplxBodyModel m = TinyModel(3);
  const std::vector<double> betas = {0.5, -2.0, 1.0};
  absl::StatusOr<std::vector<double>> j = SmplxShapeJoints(m, betas);
  ASSERT_TRUE(j.ok()) << j.status();
  ASSERT_EQ(j->size(), 72u);
  auto shaped = [&](int v, int a) {
    const int k = v * 3 + a;
    double x = m.v_template[k];
    for (int s = 0; s < 3; ++s) x += 0.01 * (k + 1) * (s + 1) * betas[s];
    return x;
  };
  for (int joint = 0; joint < 24; ++joint) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR((*j)[joint * 3 + a],
                  0.5 * shaped(joint % 4, a) + 0.5 * shaped((joint + 1) % 4, a),
                  1e-12);
    }
  }
  // Fewer betas than columns: the rest count as zero.
  EXPECT_NEAR((*SmplxShapeJoints(m, {}))[0], 0.5 * 0.0 + 0.5 * 0.3, 1e-12);
}

TEST(ShapeJointsTest, ShapeColumnsAndRefusals) {
  EXPECT_EQ(SmplxShapeColumns(TinyModel(20)), 10);  // 10 shape + 10 expression
  EXPECT_EQ(SmplxShapeColumns(TinyModel(400)), 300);  // v1.1
  EXPECT_EQ(SmplxShapeColumns(TinyModel(3)), 3);
  const SmplxBodyModel m = TinyModel(20);
  // 16 AMASS betas on a 10-shape model: zero padding is fine...
  std::vector<double> betas(16, 0.0);
  betas[9] = 1.0;
  EXPECT_TRUE(SmplxShapeJoints(m, betas).ok());
  // ...a real 11th beta is not (column 10 is an expression direction).
  betas[10] = 0.5;
  EXPECT_THAT(SmplxShapeJoints(m, betas).status().message(),
              HasSubstr("has 10 shape directions, and betas[10] = 0.5"));
  EXPECT_THAT(SmplxShapeJoints(m, {std::nan("")}).status().message(),
              HasSubstr("betas[0] is not finite"));
  SmplxBodyModel broken = m;
  broken.j_regressor.pop_back();
  EXPECT_THAT(SmplxShapeJoints(broken, {}).status().message(),
              HasSubstr("tiny.npz: body model arrays do not match"));
}

}  // namespace
}  // namespace mugl
