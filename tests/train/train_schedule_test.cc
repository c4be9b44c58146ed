// The published schedules (KL cycles, step learning rate), the epoch order
// with class balancing, the options' JSON form and the progress line.
#include "train/train_schedule.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

#include "train/train_options.h"
#include "train/train_progress.h"
#include "train/train_sampler.h"

namespace mugl {
namespace {

TEST(KlScheduleTest, MatchesThePublishedFunction) {
  // frange_cycle_linear(16, 0, 0.1, 8, 0.6): period 2, step 0.1/1.2.
  std::vector<double> w = CyclicalKlWeights(16, KlSchedule{});
  ASSERT_EQ(w.size(), 16u);
  for (int c = 0; c < 8; ++c) {
    EXPECT_DOUBLE_EQ(w[2 * c], 0.0);
    EXPECT_DOUBLE_EQ(w[2 * c + 1], 0.1 / 1.2);
  }
  // 120 steps: period 15, rising for the first 9 steps of each cycle.
  w = CyclicalKlWeights(120, KlSchedule{});
  const double step = 0.1 / 9.0;
  for (int i = 0; i < 15; ++i) {
    const double expected = i < 10 ? i * step : 0.1;
    EXPECT_NEAR(w[30 + i], expected, 1e-12) << i;
  }
  EXPECT_DOUBLE_EQ(w[119], 0.1);
}

TEST(LrScheduleTest, HalvesEveryTenEpochsAfterEpochTwenty) {
  LrSchedule s;
  EXPECT_DOUBLE_EQ(LearningRate(0, s), 0.015);
  EXPECT_DOUBLE_EQ(LearningRate(21, s), 0.015);
  EXPECT_DOUBLE_EQ(LearningRate(30, s), 0.015);
  EXPECT_DOUBLE_EQ(LearningRate(31, s), 0.0075);
  EXPECT_DOUBLE_EQ(LearningRate(41, s), 0.00375);
  EXPECT_DOUBLE_EQ(LearningRate(199, s), 0.015 * std::pow(0.5, 17));
}

TEST(LrScheduleTest, WarmupRisesLinearlyThenHolds) {
  EXPECT_DOUBLE_EQ(WarmupFactor(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(WarmupFactor(7, -3), 1.0);
  EXPECT_DOUBLE_EQ(WarmupFactor(0, 4), 0.25);
  EXPECT_DOUBLE_EQ(WarmupFactor(2, 4), 0.75);
  EXPECT_DOUBLE_EQ(WarmupFactor(3, 4), 1.0);
  EXPECT_DOUBLE_EQ(WarmupFactor(1000000, 4), 1.0);
}

TEST(SamplerTest, OversamplesEveryClassToTheLargest) {
  std::vector<int> labels = {0, 0, 0, 0, 0, 1, 1, 2};
  std::vector<int64_t> order = EpochOrder(labels, Balance::kOversample, 1, 0);
  ASSERT_EQ(order.size(), 15u);
  std::map<int, int> counts;
  std::map<int64_t, int> per_sample;
  for (int64_t i : order) {
    ++counts[labels[i]];
    ++per_sample[i];
  }
  EXPECT_EQ(counts, (std::map<int, int>{{0, 5}, {1, 5}, {2, 5}}));
  EXPECT_EQ(per_sample[7], 5);
  EXPECT_GE(per_sample[5], 2);
  EXPECT_LE(per_sample[5], 3);
  EXPECT_EQ(order, EpochOrder(labels, Balance::kOversample, 1, 0));
  EXPECT_NE(order, EpochOrder(labels, Balance::kOversample, 1, 1));
  std::vector<int64_t> plain = EpochOrder(labels, Balance::kNone, 1, 0);
  std::sort(plain.begin(), plain.end());
  EXPECT_THAT(plain, ::testing::ElementsAre(0, 1, 2, 3, 4, 5, 6, 7));
}

TEST(TrainOptionsTest, JsonRoundTripAndValidation) {
  TrainOptions o;
  o.data_path = "d.h5";
  o.seed = 42;
  o.leg_classes = {1, 2};
  o.kl_ratio = 0.5;
  o.init_checkpoint = "start.mugl";
  o.average_checkpoints = {"e60.mugl", "e70.mugl"};
  absl::StatusOr<TrainOptions> back =
      TrainOptionsFromJson(TrainOptionsToJson(o));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(TrainOptionsToJson(*back), TrainOptionsToJson(o));
  EXPECT_EQ(back->average_checkpoints, o.average_checkpoints);
  EXPECT_TRUE(ValidateTrainOptions(o).ok());
  o.balance = "sometimes";
  EXPECT_THAT(ValidateTrainOptions(o).message(),
              ::testing::HasSubstr("balance"));
  EXPECT_FALSE(TrainOptionsFromJson(nlohmann::json{{"seed", "x"}}).ok());
}

TEST(ProgressTest, ShowsEpochStepLossesRateAndEta) {
  StepReport r;
  r.epoch = 2;
  r.epochs = 200;
  r.step = 45;
  r.steps_per_epoch = 90;
  r.loss.total = 12.5;
  r.samples_per_second = 812;
  r.eta_seconds = 3725;
  const std::string line = FormatProgress(r, 0);
  EXPECT_THAT(line, ::testing::HasSubstr("epoch 3/200"));
  EXPECT_THAT(line, ::testing::HasSubstr("45/90"));
  EXPECT_THAT(line, ::testing::HasSubstr("[##########..........]"));
  EXPECT_THAT(line, ::testing::HasSubstr("812 samples/s ETA 1h02m"));
  EXPECT_EQ(FormatProgress(r, 30).size(), 30u);
  EXPECT_EQ(FormatDuration(75), "1m15s");
}

}  // namespace
}  // namespace mugl
