// LoadedModels for the server's unit tests, from the cached random
// checkpoints of test_checkpoints.h. Header-only; thread-compatible.
#ifndef MUGL_TESTS_SERVER_TEST_MODELS_H_
#define MUGL_TESTS_SERVER_TEST_MODELS_H_

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "motion/motion.h"
#include "server/models/loaded_model.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {

// A LoadedModel of the random checkpoint (version, seed), or null with a
// test failure.
inline std::shared_ptr<const server::LoadedModel> LoadRandomModel(
    const std::string& version, uint64_t seed) {
  absl::StatusOr<std::string> path = RandomCheckpointFile(version, seed);
  EXPECT_TRUE(path.ok()) << path.status();
  if (!path.ok()) return nullptr;
  absl::StatusOr<std::unique_ptr<Generator>> generator = Generator::Load(*path);
  EXPECT_TRUE(generator.ok()) << generator.status();
  if (!generator.ok()) return nullptr;
  return std::make_shared<const server::LoadedModel>(std::move(*generator),
                                                     *path, absl::Now(), seed);
}

// The largest absolute difference between two float arrays, or infinity if
// their sizes differ.
template <typename A, typename B>
double MaxAbsDiff(const A& a, const B& b) {
  if (static_cast<size_t>(a.size()) != static_cast<size_t>(b.size())) {
    return INFINITY;
  }
  double worst = 0;
  for (size_t i = 0; i < static_cast<size_t>(a.size()); ++i) {
    worst = std::max(worst, std::abs(static_cast<double>(a[i]) - b[i]));
  }
  return worst;
}

// Expects two model motions to be the same motion within `tolerance`.
inline void ExpectSameMotion(const Motion& actual, const Motion& expected,
                             double tolerance = 1e-5) {
  EXPECT_EQ(actual.index, expected.index);
  EXPECT_EQ(actual.seed, expected.seed);
  EXPECT_EQ(actual.class_id, expected.class_id);
  EXPECT_EQ(actual.num_people, expected.num_people);
  EXPECT_EQ(actual.num_frames, expected.num_frames);
  EXPECT_EQ(actual.fps, expected.fps);
  EXPECT_EQ(actual.frame, expected.frame);
  EXPECT_LE(MaxAbsDiff(actual.joints, expected.joints), tolerance);
  EXPECT_LE(MaxAbsDiff(actual.trajectory, expected.trajectory), tolerance);
  EXPECT_LE(MaxAbsDiff(actual.rotations, expected.rotations), tolerance);
}

// A fixture with two random models of the same shape and different
// weights, loaded once for the test suite: the scheduler's tests batch by
// model, so they need two.
class TwoModelsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    models_ = new std::vector<std::shared_ptr<const server::LoadedModel>>{
        LoadRandomModel("sched-a", 11), LoadRandomModel("sched-b", 12)};
  }
  static void TearDownTestSuite() {
    delete models_;
    models_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(model_a(), nullptr);
    ASSERT_NE(model_b(), nullptr);
  }

  static std::shared_ptr<const server::LoadedModel> model_a() {
    return (*models_)[0];
  }
  static std::shared_ptr<const server::LoadedModel> model_b() {
    return (*models_)[1];
  }

 private:
  static inline std::vector<std::shared_ptr<const server::LoadedModel>>*
      models_ = nullptr;
};

}  // namespace mugl::testing

#endif  // MUGL_TESTS_SERVER_TEST_MODELS_H_
