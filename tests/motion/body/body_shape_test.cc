// FitBodyShape and SkinBodyShape on synthetic SMPL-X models: the fit
// recovers the betas a skeleton was made from; the folded 24-joint skinning
// equals a straightforward 55-joint skinning whose extra joints (right eye,
// hands) have identity rotations, which proves the folding exact.
#include "motion/body/body_shape.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/body/body_model.h"
#include "motion/kinematics.h"
#include "motion/npy.h"
#include "tests/common/test_skeleton.h"
#include "tests/motion/body/synthetic_body_model.h"

namespace mugl {
namespace {

using ::mugl::testing::RandomRotmats;
using ::mugl::testing::SyntheticModelOptions;
using ::mugl::testing::SyntheticNpz;
using ::mugl::testing::SyntheticSmplxArrays;
using ::mugl::testing::SyntheticSmplxModelNpz;
using ::testing::HasSubstr;

SmplxBodyModel Model(uint32_t seed, const SyntheticModelOptions& options = {}) {
  absl::StatusOr<SmplxBodyModel> model =
      ParseSmplxBodyModel(SyntheticSmplxModelNpz(seed, options), "synthetic");
  EXPECT_TRUE(model.ok()) << model.status();
  return *model;
}

// v_template + shapedirs[..., :betas.size()] betas, in double.
std::vector<double> Shaped(const SmplxBodyModel& m,
                           const std::vector<double>& betas) {
  std::vector<double> v = m.v_template;
  for (size_t i = 0; i < v.size(); ++i) {
    for (size_t b = 0; b < betas.size(); ++b) {
      v[i] += m.shapedirs[i * m.num_shape_dirs + b] * betas[b];
    }
  }
  return v;
}

// All 55 joints: J_regressor times the shaped vertices.
std::vector<double> Joints55(const SmplxBodyModel& m,
                             const std::vector<double>& shaped) {
  std::vector<double> j(55 * 3, 0.0);
  for (int r = 0; r < 55; ++r) {
    for (int v = 0; v < m.num_vertices; ++v) {
      for (int k = 0; k < 3; ++k) {
        j[r * 3 + k] +=
            m.j_regressor[r * m.num_vertices + v] * shaped[v * 3 + k];
      }
    }
  }
  return j;
}

Skeleton SkeletonOf(const std::vector<double>& joints24) {
  std::vector<float> rest(joints24.begin(), joints24.end());
  return *MakeSkeleton(rest, testing::MuglParents());
}

TEST(BodyShapeTest, FitRecoversKnownBetas) {
  const SmplxBodyModel model = Model(21);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int num_betas : {1, 10, 20}) {
    SCOPED_TRACE(num_betas);
    std::vector<double> known(num_betas);
    for (double& b : known) b = u(rng);
    std::vector<double> target = Joints55(model, Shaped(model, known));
    target.resize(72);
    const double tau[3] = {0.3, -1.2, 2.5};
    for (int j = 0; j < 24; ++j) {
      for (int k = 0; k < 3; ++k) target[j * 3 + k] += tau[k];
    }
    absl::StatusOr<BodyShape> shape =
        FitBodyShape(model, SkeletonOf(target), num_betas);
    ASSERT_TRUE(shape.ok()) << shape.status();
    EXPECT_EQ(shape->fit_ridge, 0.0);
    // The skeleton holds floats: its rounding (about 1e-7 m at 2.5 m) is
    // all the residual there is.
    EXPECT_LT(shape->fit_rms_m, 2e-7);
    EXPECT_LT(shape->fit_max_m, 4e-7);
    ASSERT_EQ(shape->betas.size(), known.size());
    for (int b = 0; b < num_betas; ++b) {
      EXPECT_NEAR(shape->betas[b], known[b], 1e-4) << b;
    }
    // rest_joints: J(fitted betas), without the translation.
    const std::vector<double> shaped = Shaped(model, shape->betas);
    const std::vector<double> j55 = Joints55(model, shaped);
    ASSERT_EQ(shape->rest_joints.size(), 72u);
    for (int i = 0; i < 72; ++i) {
      EXPECT_NEAR(shape->rest_joints[i], j55[i], 1e-12);
      EXPECT_NEAR(shape->rest_joints[i], target[i] - tau[i % 3], 1e-6);
    }
    ASSERT_EQ(shape->rest_vertices.size(), shaped.size());
    for (size_t i = 0; i < shaped.size(); ++i) {
      EXPECT_EQ(shape->rest_vertices[i], static_cast<float>(shaped[i]));
    }
    EXPECT_EQ(shape->faces, model.faces);
    EXPECT_EQ(shape->model_source, "synthetic");
  }
}

TEST(BodyShapeTest, FitOfAnUnreachableSkeletonReportsItsResidual) {
  const SmplxBodyModel model = Model(22);
  absl::StatusOr<BodyShape> shape =
      FitBodyShape(model, testing::TestSkeleton(), 10);
  ASSERT_TRUE(shape.ok()) << shape.status();
  EXPECT_GT(shape->fit_rms_m, 1e-3);
  EXPECT_GE(shape->fit_max_m, shape->fit_rms_m);
  EXPECT_TRUE(std::isfinite(shape->fit_max_m));
}

TEST(BodyShapeTest, MoreBetasThanEquationsUseTheRidge) {
  SyntheticModelOptions options;
  options.num_shape_dirs = 100;
  const SmplxBodyModel model = Model(23, options);
  std::vector<double> known(100, 0.0);
  known[0] = 1.5;
  known[3] = -0.5;
  std::vector<double> target = Joints55(model, Shaped(model, known));
  target.resize(72);
  absl::StatusOr<BodyShape> shape =
      FitBodyShape(model, SkeletonOf(target), 100);
  ASSERT_TRUE(shape.ok()) << shape.status();
  EXPECT_EQ(shape->fit_ridge, 1e-9);
  EXPECT_LT(shape->fit_max_m, 1e-5);  // many betas reach the target
}

TEST(BodyShapeTest, BadArgumentsRefused) {
  const SmplxBodyModel model = Model(24);
  const Skeleton skeleton = testing::TestSkeleton();
  for (int num_betas : {0, -1, 21}) {
    absl::StatusOr<BodyShape> shape = FitBodyShape(model, skeleton, num_betas);
    EXPECT_EQ(shape.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(shape.status().message(), HasSubstr("1 to 20"));
  }
  std::vector<float> rest(skeleton.rest_pose.begin(),
                          skeleton.rest_pose.begin() + 69);
  std::vector<int> parents(kMuglParents, kMuglParents + 23);
  EXPECT_THAT(
      FitBodyShape(model, *MakeSkeleton(rest, parents), 10).status().message(),
      HasSubstr("23 joints"));
}

TEST(BodyShapeTest, WeightsFoldOntoTheBodyJoints) {
  const SmplxBodyModel model = Model(25);
  absl::StatusOr<BodyShape> shape =
      FitBodyShape(model, testing::TestSkeleton(), 10);
  ASSERT_TRUE(shape.ok()) << shape.status();
  const int nv = model.num_vertices;
  ASSERT_EQ(shape->skin_joints.size(), size_t(nv) * kMaxSkinInfluences);
  ASSERT_EQ(shape->skin_weights.size(), size_t(nv) * kMaxSkinInfluences);
  bool some_hand = false;
  for (int v = 0; v < nv; ++v) {
    double sum = 0;
    std::vector<double> expected(24, 0.0);
    for (int j = 0; j < 55; ++j) {
      int a = j;
      while (a >= 24) a = model.parents[a];
      expected[a] += model.weights[v * 55 + j];
      if (j >= 24 && model.weights[v * 55 + j] > 0) some_hand = true;
    }
    std::vector<double> got(24, 0.0);
    for (int i = 0; i < kMaxSkinInfluences; ++i) {
      const int j = shape->skin_joints[v * kMaxSkinInfluences + i];
      const float w = shape->skin_weights[v * kMaxSkinInfluences + i];
      ASSERT_LT(j, 24);
      if (i > 0) {  // largest first
        EXPECT_LE(w, shape->skin_weights[v * kMaxSkinInfluences + i - 1]);
      }
      got[j] += w;
      sum += w;
    }
    EXPECT_NEAR(sum, 1.0, 1e-6) << v;
    for (int j = 0; j < 24; ++j) EXPECT_NEAR(got[j], expected[j], 1e-6);
  }
  EXPECT_TRUE(some_hand);
  EXPECT_GE(shape->max_influences_used, 2);
  EXPECT_LE(shape->max_influences_used, 4);  // <= 4 per vertex, before folding
  EXPECT_EQ(shape->dropped_weight_max, 0.0);
}

TEST(BodyShapeTest, MoreThanEightInfluencesDropTheSmallest) {
  // Vertex 0 weighs on 12 body joints: the 8 largest are kept.
  std::vector<std::pair<std::string, std::string>> arrays =
      SyntheticSmplxArrays(26);
  for (auto& [name, npy] : arrays) {
    if (name != "weights") continue;
    std::vector<double> w = *NpyAsDoubles(*ParseNpy(npy));
    std::fill(w.begin(), w.begin() + 55, 0.0);
    double sum = 0;
    for (int j = 0; j < 12; ++j) sum += (w[j] = 12 - j);
    for (int j = 0; j < 12; ++j) w[j] /= sum;
    npy = SerializeNpy("<f8", {300, 55}, w.data(), w.size() * 8);
  }
  absl::StatusOr<SmplxBodyModel> model =
      ParseSmplxBodyModel(SyntheticNpz(arrays, false), "many.npz");
  ASSERT_TRUE(model.ok()) << model.status();
  absl::StatusOr<BodyShape> shape =
      FitBodyShape(*model, testing::TestSkeleton(), 10);
  ASSERT_TRUE(shape.ok()) << shape.status();
  EXPECT_EQ(shape->max_influences_used, 8);
  // Dropped: 4 + 3 + 2 + 1 of 78.
  EXPECT_NEAR(shape->dropped_weight_max, 10.0 / 78.0, 1e-12);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(shape->skin_joints[i], i);
    EXPECT_NEAR(shape->skin_weights[i], (12.0 - i) / 68.0, 1e-7);
  }
}

// A straightforward LBS with all 55 joints: 55-joint FK on J_regressor's
// joints with `rotmats` for the first 24 and the identity for the others.
std::vector<double> Skin55(const SmplxBodyModel& m,
                           const std::vector<double>& shaped,
                           const float* rotmats, const double translation[3]) {
  const std::vector<double> j = Joints55(m, shaped);
  std::vector<std::array<double, 12>> g(55);
  for (int a = 0; a < 55; ++a) {
    double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (a < 24) std::copy(rotmats + a * 9, rotmats + a * 9 + 9, r);
    const int p = m.parents[a];
    double o[3];
    for (int k = 0; k < 3; ++k)
      o[k] = j[a * 3 + k] - (p < 0 ? 0 : j[p * 3 + k]);
    for (int x = 0; x < 3; ++x) {
      for (int y = 0; y < 3; ++y) {
        g[a][x * 4 + y] = p < 0 ? r[x * 3 + y]
                                : g[p][x * 4] * r[y] +
                                      g[p][x * 4 + 1] * r[3 + y] +
                                      g[p][x * 4 + 2] * r[6 + y];
      }
      g[a][x * 4 + 3] = p < 0 ? o[x]
                              : g[p][x * 4] * o[0] + g[p][x * 4 + 1] * o[1] +
                                    g[p][x * 4 + 2] * o[2] + g[p][x * 4 + 3];
    }
  }
  std::vector<double> out(shaped.size(), 0.0);
  for (int v = 0; v < m.num_vertices; ++v) {
    for (int a = 0; a < 55; ++a) {
      const double w = m.weights[v * 55 + a];
      if (w == 0) continue;
      double d[3];
      for (int k = 0; k < 3; ++k) d[k] = shaped[v * 3 + k] - j[a * 3 + k];
      for (int x = 0; x < 3; ++x) {
        out[v * 3 + x] += w * (g[a][x * 4] * d[0] + g[a][x * 4 + 1] * d[1] +
                               g[a][x * 4 + 2] * d[2] + g[a][x * 4 + 3]);
      }
    }
    for (int x = 0; x < 3; ++x) out[v * 3 + x] += translation[x];
  }
  return out;
}

TEST(BodyShapeTest, SkinningEqualsFullSmplxSkinning) {
  for (bool float32 : {false, true}) {
    SyntheticModelOptions options;
    options.float32 = float32;
    const SmplxBodyModel model = Model(27, options);
    absl::StatusOr<BodyShape> shape =
        FitBodyShape(model, testing::TestSkeleton(), 10);
    ASSERT_TRUE(shape.ok()) << shape.status();
    // The shaped mesh as the shape holds it (floats), in double.
    const std::vector<double> shaped(shape->rest_vertices.begin(),
                                     shape->rest_vertices.end());
    std::mt19937 rng(8);
    for (int pose = 0; pose < 5; ++pose) {
      std::vector<float> rotmats(24 * 9);
      RandomRotmats(rng, 24, rotmats.data());
      const float translation[3] = {0.5f * pose, -0.25f, 1.0f};
      const double translation_d[3] = {translation[0], translation[1],
                                       translation[2]};
      std::vector<float> got;
      SkinBodyShape(*shape, rotmats.data(), translation, &got);
      // Joints from the floats' mesh differ from rest_joints by float
      // rounding only.
      const std::vector<double> want =
          Skin55(model, shaped, rotmats.data(), translation_d);
      ASSERT_EQ(got.size(), want.size());
      double worst = 0;
      for (size_t i = 0; i < got.size(); ++i) {
        worst = std::max(worst, std::abs(got[i] - want[i]));
      }
      EXPECT_LT(worst, 1e-5) << "pose " << pose;
    }
    // The identity pose is the rest mesh plus the translation.
    std::vector<float> identity(24 * 9, 0.0f);
    for (int j = 0; j < 24; ++j) {
      identity[j * 9] = identity[j * 9 + 4] = identity[j * 9 + 8] = 1;
    }
    const float zero[3] = {0, 0, 0};
    std::vector<float> rest;
    SkinBodyShape(*shape, identity.data(), zero, &rest);
    for (size_t i = 0; i < rest.size(); ++i) {
      EXPECT_NEAR(rest[i], shape->rest_vertices[i], 1e-6);
    }
  }
}

}  // namespace
}  // namespace mugl
