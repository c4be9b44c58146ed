// mugl-train's engine on a tiny generated data file: the loss falls, a
// stopped and resumed run ends bit for bit where an uninterrupted one does,
// and its checkpoints load in the Generator with "trained" provenance.
#include "train/trainer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "absl/strings/match.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "tests/train/tiny_training_data.h"
#include "train/dataset_distill.h"

namespace mugl {
namespace {

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/trainer_test_" +
                          std::to_string(getpid()) + "_" + name;
  return dir;
}

const std::string& DataFile() {
  static const std::string* path = [] {
    auto* p = new std::string(Dir("data.h5"));
    WriteTinyTrainingData(*p, 5);
    return p;
  }();
  return *path;
}

TrainOptions Tiny(const std::string& out) {
  TrainOptions o;
  o.data_path = DataFile();
  o.out_dir = out;
  o.batch_size = 8;
  o.epochs = 3;
  o.threads = 1;
  o.seed = 17;
  o.lr = 0.003;
  o.save_every = 0;
  return o;
}

std::vector<nlohmann::json> ReadLog(const std::string& dir) {
  std::ifstream in(dir + "/train.jsonl");
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) {
    lines.push_back(nlohmann::json::parse(line));
  }
  return lines;
}

// Trains `o` to its end.
void Train(const TrainOptions& o) {
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> summary = (*trainer)->Run(nullptr, {});
  ASSERT_TRUE(summary.ok()) << summary.status();
}

// Runs `o`, which stops early (max_steps), into *summary.
void RunUntilStopped(const TrainOptions& o, TrainSummary* summary) {
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> s = (*trainer)->Run(nullptr, {});
  ASSERT_TRUE(s.ok()) << s.status();
  *summary = *std::move(s);
}

// Two 3-epoch runs in these folders ended bit for bit alike: every weight of
// final.mugl and every epoch's loss.
void ExpectSameRun(const std::string& dir_a, const std::string& dir_b) {
  Checkpoint x = *ReadCheckpoint(dir_a + "/final.mugl");
  Checkpoint y = *ReadCheckpoint(dir_b + "/final.mugl");
  ASSERT_EQ(x.weights.size(), y.weights.size());
  for (size_t i = 0; i < x.weights.size(); ++i) {
    EXPECT_TRUE(torch::equal(x.weights[i].second, y.weights[i].second))
        << x.weights[i].first;
  }
  std::vector<nlohmann::json> lx = ReadLog(dir_a);
  std::vector<nlohmann::json> ly = ReadLog(dir_b);
  ASSERT_EQ(lx.size(), 3u);
  ASSERT_EQ(ly.size(), 3u);
  for (int e = 0; e < 3; ++e) EXPECT_EQ(lx[e]["loss"], ly[e]["loss"]) << e;
}

TEST(TrainerTest, LossFallsAndTheCheckpointLoads) {
  TrainOptions o = Tiny(Dir("falls"));
  o.epochs = 6;
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  int reports = 0;
  absl::StatusOr<TrainSummary> summary =
      (*trainer)->Run(nullptr, [&](const StepReport& r) {
        ++reports;
        EXPECT_EQ(r.steps_per_epoch, 3);
      });
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(reports, 18);
  EXPECT_EQ(summary->epochs_done, 6);
  std::vector<nlohmann::json> log = ReadLog(o.out_dir);
  ASSERT_EQ(log.size(), 6u);
  const double first =
      log[0]["l3d"].get<double>() + log[0]["l6d"].get<double>();
  const double last = log[5]["l3d"].get<double>() + log[5]["l6d"].get<double>();
  EXPECT_LT(last, 0.8 * first);
  EXPECT_LT(log[5]["loss"].get<double>(), log[0]["loss"].get<double>());

  EXPECT_EQ(summary->last_checkpoint, o.out_dir + "/final.mugl");
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Load(summary->last_checkpoint);
  ASSERT_TRUE(generator.ok()) << generator.status();
  const Manifest& m = (*generator)->manifest();
  EXPECT_EQ(m.model_version, "mugl-trained-e6-s18");
  EXPECT_EQ(m.provenance.kind, "trained");
  EXPECT_EQ(m.provenance.source_sha256.size(), 64u);
  EXPECT_EQ(m.provenance.details["epoch"], 6);
  EXPECT_EQ(m.provenance.details["options"]["batch_size"], 8);
  EXPECT_TRUE((*generator)->GenerateRequest(0, 1, 2, 0, {}).ok());
}

TEST(TrainerTest, ResumeRepeatsAnUninterruptedRun) {
  TrainOptions straight = Tiny(Dir("straight"));
  ASSERT_NO_FATAL_FAILURE(Train(straight));

  TrainOptions first = Tiny(Dir("stopped"));
  first.max_steps = 4;  // stops inside epoch 2
  TrainSummary stopped;
  ASSERT_NO_FATAL_FAILURE(RunUntilStopped(first, &stopped));
  EXPECT_TRUE(stopped.stopped_early);
  EXPECT_EQ(stopped.last_checkpoint,
            first.out_dir + "/stopped-e0001-s000001.mugl");

  absl::StatusOr<TrainOptions> resumed =
      ReadResumeOptions(stopped.last_checkpoint);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->batch_size, 8);
  ASSERT_NO_FATAL_FAILURE(Train(*resumed));

  EXPECT_EQ(
      ReadCheckpoint(straight.out_dir + "/final.mugl")->manifest.model_version,
      ReadCheckpoint(first.out_dir + "/final.mugl")->manifest.model_version);
  ExpectSameRun(straight.out_dir, first.out_dir);
}

// --kl-early-epochs N is a run with the early KL weight stopped after N
// epochs and resumed with the ordinary one: bit for bit.
TEST(TrainerTest, EarlyKlEpochsAreAStoppedRunResumedWithTheOrdinaryWeight) {
  TrainOptions straight = Tiny(Dir("kl_early"));
  straight.kl_early_epochs = 1;
  straight.kl_early_start = 0.5;
  straight.kl_early_max = 3.0;
  ASSERT_NO_FATAL_FAILURE(Train(straight));

  TrainOptions first = Tiny(Dir("kl_early_chain"));
  first.kl_start = 0.5;
  first.kl_stop = 3.0;
  first.max_steps = 3;  // one epoch
  TrainSummary stopped;
  ASSERT_NO_FATAL_FAILURE(RunUntilStopped(first, &stopped));
  EXPECT_EQ(stopped.last_checkpoint,
            first.out_dir + "/stopped-e0001-s000000.mugl");
  absl::StatusOr<TrainOptions> resumed =
      ReadResumeOptions(stopped.last_checkpoint);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  resumed->kl_start = TrainOptions().kl_start;
  resumed->kl_stop = TrainOptions().kl_stop;
  resumed->max_steps = -1;
  ASSERT_NO_FATAL_FAILURE(Train(*resumed));
  ExpectSameRun(straight.out_dir, first.out_dir);

  // And the flag does something: without it the run differs.
  TrainOptions plain = Tiny(Dir("kl_early_off"));
  ASSERT_NO_FATAL_FAILURE(Train(plain));
  Checkpoint x = *ReadCheckpoint(straight.out_dir + "/final.mugl");
  Checkpoint z = *ReadCheckpoint(plain.out_dir + "/final.mugl");
  bool differs_from_plain = false;
  for (size_t i = 0; i < x.weights.size(); ++i) {
    differs_from_plain |=
        !torch::equal(x.weights[i].second, z.weights[i].second);
  }
  EXPECT_TRUE(differs_from_plain);
  EXPECT_NE(ReadLog(straight.out_dir)[0]["loss"],
            ReadLog(plain.out_dir)[0]["loss"]);

  TrainOptions bad = Tiny(Dir("kl_early_bad"));
  bad.kl_early_epochs = -1;
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("kl-early-epochs"));
}

// --lr-warmup-steps K: the steps' learning rate rises as (g + 1) / K of the
// schedule's over the run's first K global steps, and a run stopped inside
// the warm-up and resumed is the uninterrupted one, bit for bit.
TEST(TrainerTest, LrWarmupRisesOverTheFirstStepsAndSurvivesAResume) {
  TrainOptions straight = Tiny(Dir("warmup"));
  straight.lr_warmup_steps = 5;  // 3 steps an epoch: ends inside epoch 1
  std::vector<double> rates;
  {
    auto trainer = Trainer::Create(straight);
    ASSERT_TRUE(trainer.ok()) << trainer.status();
    ASSERT_TRUE(
        (*trainer)
            ->Run(nullptr, [&](const StepReport& r) { rates.push_back(r.lr); })
            .ok());
  }
  ASSERT_EQ(rates.size(), 9u);
  for (int g = 0; g < 9; ++g) {
    EXPECT_DOUBLE_EQ(rates[g], straight.lr * std::min(1.0, (g + 1) / 5.0)) << g;
  }

  TrainOptions first = Tiny(Dir("warmup_chain"));
  first.lr_warmup_steps = 5;
  first.max_steps = 2;  // inside the warm-up
  TrainSummary stopped;
  ASSERT_NO_FATAL_FAILURE(RunUntilStopped(first, &stopped));
  absl::StatusOr<TrainOptions> resumed =
      ReadResumeOptions(stopped.last_checkpoint);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->lr_warmup_steps, 5);
  resumed->max_steps = -1;
  ASSERT_NO_FATAL_FAILURE(Train(*resumed));
  ExpectSameRun(straight.out_dir, first.out_dir);

  TrainOptions bad = Tiny(Dir("warmup_bad"));
  bad.lr_warmup_steps = -1;
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("lr-warmup-steps"));
}

// --freeze-prior: z_pre ends the run exactly as it was initialised, while
// the network around it trains; without the flag z_pre moves.
TEST(TrainerTest, FreezePriorKeepsTheInitialPrior) {
  TrainOptions init = Tiny(Dir("prior_init"));
  init.max_steps = 0;
  TrainSummary initial;
  ASSERT_NO_FATAL_FAILURE(RunUntilStopped(init, &initial));

  TrainOptions frozen = Tiny(Dir("prior_frozen"));
  frozen.freeze_prior = true;
  ASSERT_NO_FATAL_FAILURE(Train(frozen));
  TrainOptions trained = Tiny(Dir("prior_trained"));
  ASSERT_NO_FATAL_FAILURE(Train(trained));

  auto weight = [](const std::string& path, const std::string& name) {
    Checkpoint c = *ReadCheckpoint(path);
    for (auto& [key, value] : c.weights) {
      if (key == name) return value;
    }
    ADD_FAILURE() << name << " not in " << path;
    return torch::Tensor();
  };
  const std::string start = initial.last_checkpoint;
  const std::string frozen_end = frozen.out_dir + "/final.mugl";
  const std::string trained_end = trained.out_dir + "/final.mugl";
  EXPECT_TRUE(
      torch::equal(weight(start, "z_pre"), weight(frozen_end, "z_pre")));
  EXPECT_FALSE(
      torch::equal(weight(start, "z_pre"), weight(trained_end, "z_pre")));
  EXPECT_FALSE(torch::equal(weight(start, "latent2hidden.weight"),
                            weight(frozen_end, "latent2hidden.weight")));
}

// --precise-bn-batches N: the run trains exactly as without it, then only
// the BatchNorm running statistics change (counted over the N batches); the
// prior's latents give the decoder other statistics than the posterior's;
// --epochs 0 on an --init-checkpoint does the same to an existing network.
TEST(TrainerTest, PreciseBatchNormReplacesOnlyTheRunningStatistics) {
  TrainOptions plain = Tiny(Dir("bn_plain"));
  ASSERT_NO_FATAL_FAILURE(Train(plain));
  TrainOptions posterior = Tiny(Dir("bn_posterior"));
  posterior.precise_bn_batches = 2;
  ASSERT_NO_FATAL_FAILURE(Train(posterior));
  TrainOptions prior = Tiny(Dir("bn_prior"));
  prior.precise_bn_batches = 2;
  prior.precise_bn_source = "prior";
  ASSERT_NO_FATAL_FAILURE(Train(prior));
  TrainOptions again = Tiny(Dir("bn_again"));
  again.init_checkpoint = plain.out_dir + "/final.mugl";
  again.epochs = 0;
  again.precise_bn_batches = 2;
  ASSERT_NO_FATAL_FAILURE(Train(again));

  Checkpoint a = *ReadCheckpoint(plain.out_dir + "/final.mugl");
  Checkpoint b = *ReadCheckpoint(posterior.out_dir + "/final.mugl");
  Checkpoint c = *ReadCheckpoint(prior.out_dir + "/final.mugl");
  Checkpoint d = *ReadCheckpoint(again.out_dir + "/final.mugl");
  ASSERT_EQ(a.weights.size(), b.weights.size());
  int statistics = 0, moved = 0, decoder_moved_by_prior = 0;
  for (size_t i = 0; i < a.weights.size(); ++i) {
    const std::string& name = a.weights[i].first;
    const torch::Tensor& x = a.weights[i].second;
    if (absl::StrContains(name, "num_batches_tracked")) {
      EXPECT_EQ(x.item<int64_t>(), 9) << name;  // 3 epochs of 3 steps
      EXPECT_EQ(b.weights[i].second.item<int64_t>(), 2) << name;
      EXPECT_EQ(d.weights[i].second.item<int64_t>(), 2) << name;
    } else if (absl::StrContains(name, "running_")) {
      ++statistics;
      moved += !torch::equal(x, b.weights[i].second);
      EXPECT_FALSE(torch::equal(x, d.weights[i].second)) << name;
      if (absl::StartsWith(name, "decode_t")) {
        decoder_moved_by_prior +=
            !torch::equal(b.weights[i].second, c.weights[i].second);
      } else if (absl::StartsWith(name, "encode")) {
        // The encoder sees the same batches whichever the latents.
        EXPECT_TRUE(torch::equal(b.weights[i].second, c.weights[i].second))
            << name;
      }
    } else {
      EXPECT_TRUE(torch::equal(x, b.weights[i].second)) << name;
      EXPECT_TRUE(torch::equal(x, c.weights[i].second)) << name;
      EXPECT_TRUE(torch::equal(x, d.weights[i].second)) << name;
    }
  }
  EXPECT_GT(statistics, 0);
  EXPECT_EQ(moved, statistics);
  EXPECT_GT(decoder_moved_by_prior, 0);

  TrainOptions bad = Tiny(Dir("bn_bad"));
  bad.precise_bn_batches = -1;
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("precise-bn-batches"));
  bad = Tiny(Dir("bn_bad"));
  bad.precise_bn_source = "maybe";
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("precise-bn-source"));
  bad = Tiny(Dir("bn_bad"));
  bad.epochs = -1;
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("epochs"));
}

// --average-checkpoints: the run starts from the mean of the init
// checkpoint's trained parameters and the listed ones'; the BatchNorm
// running statistics stay the init checkpoint's; the sources are in the
// provenance; bad input is refused with the flag or file named.
TEST(TrainerTest, AverageCheckpointsStartsFromTheParametersMean) {
  const std::string dir = Dir("average");
  ASSERT_EQ(system(("mkdir -p " + dir).c_str()), 0);
  std::vector<std::string> paths;
  std::vector<Checkpoint> sources;
  for (uint64_t seed : {1, 2, 3}) {
    paths.push_back(dir + "/source-" + std::to_string(seed) + ".mugl");
    sources.push_back(*MakeRandomCheckpoint(SyntheticManifest("avg-v1"), seed));
    // Distinct running statistics, so that whose are kept shows.
    for (auto& [name, tensor] : sources.back().weights) {
      if (absl::StrContains(name, "running_mean"))
        tensor.fill_(static_cast<double>(seed));
    }
    ASSERT_TRUE(WriteCheckpoint(paths.back(), sources.back()).ok());
  }
  TrainOptions o = Tiny(dir + "/run");
  o.init_checkpoint = paths[0];
  o.average_checkpoints = {paths[1], paths[2]};
  o.epochs = 0;
  ASSERT_NO_FATAL_FAILURE(Train(o));
  Checkpoint out = *ReadCheckpoint(o.out_dir + "/final.mugl");
  ASSERT_EQ(out.weights.size(), sources[0].weights.size());
  int averaged = 0;
  for (size_t i = 0; i < out.weights.size(); ++i) {
    const std::string& name = out.weights[i].first;
    const torch::Tensor& got = out.weights[i].second;
    ASSERT_EQ(name, sources[0].weights[i].first);
    if (absl::StrContains(name, "running_") ||
        absl::StrContains(name, "num_batches_tracked")) {
      EXPECT_TRUE(torch::equal(got, sources[0].weights[i].second)) << name;
      continue;
    }
    const torch::Tensor mean =
        (sources[0].weights[i].second.to(torch::kDouble) +
         sources[1].weights[i].second.to(torch::kDouble) +
         sources[2].weights[i].second.to(torch::kDouble)) /
        3.0;
    EXPECT_TRUE(torch::allclose(got.to(torch::kDouble), mean, 0, 1e-6)) << name;
    averaged += !torch::equal(got, sources[0].weights[i].second);
  }
  EXPECT_GT(averaged, 10);
  const nlohmann::json& with = out.manifest.provenance.details["averaged_with"];
  ASSERT_EQ(with.size(), 2u);
  EXPECT_EQ(with[1]["checkpoint"], paths[2]);
  EXPECT_EQ(with[1]["checkpoint_sha256"].get<std::string>().size(), 64u);

  TrainOptions bad = o;
  bad.init_checkpoint.clear();
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("average-checkpoints"));
  bad = o;
  bad.average_checkpoints = {paths[1], dir + "/missing.mugl"};
  EXPECT_THAT(Trainer::Create(bad).status().message(),
              ::testing::HasSubstr("missing.mugl"));
}

TEST(TrainerTest, FineTunesFromACheckpointAndRefusesBadInput) {
  const std::string dir = Dir("init");
  ASSERT_EQ(system(("mkdir -p " + dir).c_str()), 0);
  Checkpoint init = *MakeRandomCheckpoint(SyntheticManifest("base-v1"), 9);
  ASSERT_TRUE(WriteCheckpoint(dir + "/base.mugl", init).ok());
  TrainOptions o = Tiny(dir);
  o.init_checkpoint = dir + "/base.mugl";
  o.max_steps = 0;  // saves the starting point as it is
  auto t = Trainer::Create(o);
  ASSERT_TRUE(t.ok()) << t.status();
  absl::StatusOr<TrainSummary> s = (*t)->Run(nullptr, {});
  ASSERT_TRUE(s.ok());
  Checkpoint out = *ReadCheckpoint(s->last_checkpoint);
  EXPECT_EQ(out.manifest.class_names, init.manifest.class_names);
  EXPECT_EQ(out.manifest.provenance.details["init_model_version"], "base-v1");
  for (size_t i = 0; i < init.weights.size(); ++i) {
    EXPECT_TRUE(torch::equal(out.weights[i].second, init.weights[i].second))
        << init.weights[i].first;
  }
  TrainOptions bad = Tiny(dir);
  bad.data_path = dir + "/absent.h5";
  EXPECT_EQ(Trainer::Create(bad).status().code(), absl::StatusCode::kNotFound);
  bad = Tiny(dir);
  bad.balance = "maybe";
  EXPECT_EQ(Trainer::Create(bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  // A resume whose sidecar is missing.
  EXPECT_FALSE(ReadResumeOptions(dir + "/base.mugl").ok());
}

}  // namespace
}  // namespace mugl
