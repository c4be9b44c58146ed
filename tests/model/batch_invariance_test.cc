// Batch invariance of the served (fast) path: a motion's joints, trajectory
// and rotations are the same bytes whatever it is batched with, its position
// in the batch, the batch size (1 to 64), the thread count (1, 2) and other
// calls running at the same time; prefix stability is bitwise; and the same
// bytes whichever vector instructions the kernels use (scalar, AVX2,
// AVX-512: those this CPU has). With a random network and, when ../shared
// holds them, the published weights.
#include <atomic>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "gtest/gtest.h"
#include "model/checkpoint.h"
#include "model/cpu_features.h"
#include "model/generator.h"
#include "model/importer.h"
#include "model/mugl_net.h"
#include "model/random_checkpoint.h"
#include "tests/common/shared_data.h"

namespace mugl {
namespace {

enum class Weights { kRandom, kPublished };

const Checkpoint* CheckpointFor(Weights weights) {
  if (weights == Weights::kRandom) {
    static const Checkpoint* random = new Checkpoint(*MakeRandomCheckpoint(
        SyntheticManifest("random-batch-invariance-test"), 23));
    return random;
  }
  static const Checkpoint* published = []() -> const Checkpoint* {
    if (!testing::HaveSharedFile("model_199.pt")) return nullptr;
    auto imported = ImportPublished(SourcesInDirectory(testing::SharedDir()));
    if (!imported.ok()) return nullptr;
    return new Checkpoint(*std::move(imported));
  }();
  return published;
}

// Byte equality of everything a motion carries.
::testing::AssertionResult SameBytes(const Motion& a, const Motion& b) {
  if (a.index != b.index || a.seed != b.seed || a.class_id != b.class_id ||
      a.num_people != b.num_people || a.num_frames != b.num_frames ||
      a.frame != b.frame || a.upsampled != b.upsampled) {
    return ::testing::AssertionFailure() << "metadata differs";
  }
  auto same = [](const std::vector<float>& x, const std::vector<float>& y) {
    return x.size() == y.size() &&
           (x.empty() ||
            std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0);
  };
  if (!same(a.joints, b.joints)) {
    return ::testing::AssertionFailure() << "joints differ";
  }
  if (!same(a.trajectory, b.trajectory)) {
    return ::testing::AssertionFailure() << "trajectory differs";
  }
  if (!same(a.rotations, b.rotations)) {
    return ::testing::AssertionFailure() << "rotations differ";
  }
  return ::testing::AssertionSuccess();
}

// Options a request may ask for, each motion of the pool taking one.
OutputOptions OptionsFor(int i) {
  OutputOptions options;
  options.include_rotations = i % 2 == 0;
  options.upsample = i % 3 == 0;
  options.frame =
      i % 4 < 2 ? CoordinateFrame::kCamera : CoordinateFrame::kYUpCentered;
  return options;
}

// 64 motions of mixed classes (one- and two-person), viewpoints, seeds,
// indices (so mixed lengths) and options.
std::vector<MotionSpec> Pool(int viewpoints) {
  std::vector<MotionSpec> pool;
  for (int i = 0; i < 64; ++i) {
    pool.push_back(MotionSpec{(i * 37 + 5) % 120, i % viewpoints,
                              uint64_t(1000 + i % 7), i / 7 + 3 * (i % 2),
                              OptionsFor(i)});
  }
  return pool;
}

class BatchInvarianceTest : public ::testing::TestWithParam<Weights> {
 protected:
  void SetUp() override {
    checkpoint_ = CheckpointFor(GetParam());
    if (!checkpoint_) {
      GTEST_SKIP() << "needs the published weights at "
                   << testing::SharedFile("model_199.pt");
    }
  }
  std::unique_ptr<Generator> MakeGenerator(int threads) {
    auto generator =
        Generator::Create(*checkpoint_, {DecodePath::kFast, threads});
    EXPECT_TRUE(generator.ok()) << generator.status();
    return generator.ok() ? *std::move(generator) : nullptr;
  }
  const Checkpoint* checkpoint_ = nullptr;
};

// Every position of every batch size from 2 to 64, on 1 and 2 threads, holds
// a pool motion that must equal the motion generated alone (on one thread).
TEST_P(BatchInvarianceTest, AMotionAloneEqualsItAtEveryPositionOfEveryBatch) {
  auto reference = MakeGenerator(1);
  ASSERT_NE(reference, nullptr);
  const std::vector<MotionSpec> pool = Pool(reference->num_viewpoints());
  std::vector<Motion> alone;
  for (const MotionSpec& spec : pool) {
    auto motion = reference->Generate({spec});
    ASSERT_TRUE(motion.ok()) << motion.status();
    alone.push_back(std::move((*motion)[0]));
  }
  for (int threads : {1, 2}) {
    auto generator = MakeGenerator(threads);
    ASSERT_NE(generator, nullptr);
    for (int n = 1; n <= 64; ++n) {
      for (int shift : {0, 29}) {
        std::vector<MotionSpec> batch;
        std::vector<int> source;
        for (int p = 0; p < n; ++p) {
          source.push_back((p + shift + n) % 64);
          batch.push_back(pool[source.back()]);
        }
        auto motions = generator->Generate(batch);
        ASSERT_TRUE(motions.ok()) << motions.status();
        for (int p = 0; p < n; ++p) {
          ASSERT_TRUE(SameBytes((*motions)[p], alone[source[p]]))
              << "threads " << threads << ", batch " << n << ", position " << p
              << ", pool motion " << source[p];
        }
      }
    }
  }
}

// One motion at each position of batches of several sizes, among others.
TEST_P(BatchInvarianceTest, OneMotionAtEachPositionAmongOthers) {
  auto generator = MakeGenerator(2);
  ASSERT_NE(generator, nullptr);
  const std::vector<MotionSpec> pool = Pool(generator->num_viewpoints());
  MotionSpec target{93, 0, 77, 5, OptionsFor(0)};
  auto alone = generator->Generate({target});
  ASSERT_TRUE(alone.ok()) << alone.status();
  for (int n : {2, 7, 8, 9, 16, 33, 64}) {
    for (int position = 0; position < n; ++position) {
      std::vector<MotionSpec> batch(pool.begin(), pool.begin() + n);
      batch[position] = target;
      auto motions = generator->Generate(batch);
      ASSERT_TRUE(motions.ok()) << motions.status();
      ASSERT_TRUE(SameBytes((*motions)[position], (*alone)[0]))
          << "batch " << n << ", position " << position;
    }
  }
}

// Motion i of a request of count N is motion i of the same request of any
// larger count.
TEST_P(BatchInvarianceTest, PrefixesAreBitwiseStable) {
  auto generator = MakeGenerator(2);
  ASSERT_NE(generator, nullptr);
  for (int cls : {4, 61}) {
    auto longest = generator->GenerateRequest(cls, 2024, 64, 1, OptionsFor(0));
    ASSERT_TRUE(longest.ok()) << longest.status();
    for (int count : {1, 2, 3, 8, 9, 17, 40}) {
      auto shorter =
          generator->GenerateRequest(cls, 2024, count, 1, OptionsFor(0));
      ASSERT_TRUE(shorter.ok()) << shorter.status();
      for (int i = 0; i < count; ++i) {
        ASSERT_TRUE(SameBytes((*shorter)[i], (*longest)[i]))
            << "class " << cls << ", count " << count << ", motion " << i;
      }
    }
  }
}

// Calls from other threads at the same time (the server's load) change
// nothing.
TEST_P(BatchInvarianceTest, OtherCallsAtTheSameTimeChangeNothing) {
  auto generator = MakeGenerator(2);
  ASSERT_NE(generator, nullptr);
  const std::vector<MotionSpec> pool = Pool(generator->num_viewpoints());
  const MotionSpec target{12, 0, 5150, 2, OptionsFor(0)};
  auto alone = generator->Generate({target});
  ASSERT_TRUE(alone.ok()) << alone.status();

  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::vector<std::thread> load;
  for (int t = 0; t < 4; ++t) {
    load.emplace_back([&, t] {
      for (int round = 0; round < 1000 && !stop.load(); ++round) {
        const int n = 1 + (round * 7 + t * 13) % 40;
        std::vector<MotionSpec> batch(pool.begin(), pool.begin() + n);
        if (!generator->Generate(batch).ok()) failures.fetch_add(1);
      }
    });
  }
  for (int repeat = 0; repeat < 40; ++repeat) {
    std::vector<MotionSpec> batch(pool.begin(), pool.begin() + repeat % 20);
    batch.push_back(target);
    auto motions = generator->Generate(batch);
    ASSERT_TRUE(motions.ok()) << motions.status();
    EXPECT_TRUE(SameBytes(motions->back(), (*alone)[0])) << "repeat " << repeat;
  }
  stop.store(true);
  for (std::thread& thread : load) thread.join();
  EXPECT_EQ(failures.load(), 0);
}

// The decoder's raw outputs, all 64 frames: each motion of a batch of 21 is
// the bytes of the same motion decoded alone, from a misaligned copy of its
// inputs (so the caller's alignment does not matter either).
TEST_P(BatchInvarianceTest, RawDecodeIsBitwiseTheSameAlone) {
  auto generator = MakeGenerator(1);
  ASSERT_NE(generator, nullptr);
  const int n = 21;
  std::vector<float> latents(n * 352), views(n * 6);
  std::vector<int> classes(n);
  for (int i = 0; i < n; ++i) {
    generator->SampleLatent(99, i, latents.data() + i * 352, nullptr);
    for (int k = 0; k < 6; ++k) views[i * 6 + k] = 0.1f * ((i + k) % 5) - 0.2f;
    classes[i] = (i * 41) % 120;
  }
  auto batch = generator->DecodeRaw(latents, classes, views);
  ASSERT_TRUE(batch.ok()) << batch.status();
  for (int i = 0; i < n; ++i) {
    std::vector<float> latent(353), view(7);
    std::memcpy(latent.data() + 1, latents.data() + i * 352, 352 * 4);
    std::memcpy(view.data() + 1, views.data() + i * 6, 6 * 4);
    auto one = generator->DecodeRaw(absl::MakeConstSpan(latent.data() + 1, 352),
                                    absl::MakeConstSpan(&classes[i], 1),
                                    absl::MakeConstSpan(view.data() + 1, 6));
    ASSERT_TRUE(one.ok()) << one.status();
    auto same = [&](const std::vector<float>& all,
                    const std::vector<float>& single) {
      const size_t per = single.size();
      return std::memcmp(all.data() + i * per, single.data(),
                         per * sizeof(float)) == 0;
    };
    EXPECT_TRUE(same(batch->hidden, one->hidden)) << i;
    EXPECT_TRUE(same(batch->seq, one->seq)) << i;
    EXPECT_TRUE(same(batch->rot6d, one->rot6d)) << i;
    EXPECT_TRUE(same(batch->root, one->root)) << i;
  }
}

// The kernels chosen by CPU features (cpu_features.h) compute each element
// by the same operations: a batch generated with the scalar, AVX2 and
// AVX-512 kernels (each this CPU has) is the same bytes, motions and raw
// decode alike.
TEST_P(BatchInvarianceTest, EveryVectorIsaGivesTheSameBytes) {
  const std::vector<MotionSpec> pool =
      Pool(checkpoint_->manifest.num_viewpoints());
  auto generator = MakeGenerator(2);
  ASSERT_NE(generator, nullptr);
  std::vector<float> latents(pool.size() * NetDims::kLatent);
  std::vector<int> classes;
  for (size_t i = 0; i < pool.size(); ++i) {
    generator->SampleLatent(pool[i].seed, pool[i].index,
                            latents.data() + i * NetDims::kLatent, nullptr);
    classes.push_back(pool[i].class_id);
  }
  const std::vector<float> views(pool.size() * NetDims::kViewDim, 0.25f);

  std::optional<ScopedVectorIsaLimit> scalar(std::in_place, VectorIsa::kScalar);
  auto want = generator->Generate(pool);
  ASSERT_TRUE(want.ok()) << want.status();
  auto want_raw = generator->DecodeRaw(latents, classes, views);
  ASSERT_TRUE(want_raw.ok()) << want_raw.status();
  scalar.reset();
  int compared = 0;
  for (VectorIsa isa : {VectorIsa::kAvx2Fma, VectorIsa::kAvx512}) {
    if (static_cast<int>(isa) > static_cast<int>(CpuVectorIsa())) break;
    const ScopedVectorIsaLimit limit(isa);
    ASSERT_EQ(ActiveVectorIsa(), isa);
    auto got = generator->Generate(pool);
    ASSERT_TRUE(got.ok()) << got.status();
    for (size_t i = 0; i < pool.size(); ++i) {
      EXPECT_TRUE(SameBytes((*got)[i], (*want)[i]))
          << VectorIsaName(isa) << " against scalar, motion " << i;
    }
    auto raw = generator->DecodeRaw(latents, classes, views);
    ASSERT_TRUE(raw.ok()) << raw.status();
    auto same = [](const std::vector<float>& x, const std::vector<float>& y) {
      return x.size() == y.size() &&
             std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
    };
    EXPECT_TRUE(same(raw->hidden, want_raw->hidden)) << VectorIsaName(isa);
    EXPECT_TRUE(same(raw->seq, want_raw->seq)) << VectorIsaName(isa);
    EXPECT_TRUE(same(raw->rot6d, want_raw->rot6d)) << VectorIsaName(isa);
    EXPECT_TRUE(same(raw->root, want_raw->root)) << VectorIsaName(isa);
    ++compared;
  }
  // What this CPU could compare (a CPU without AVX2 has only the scalar
  // kernels, which the other tests cover).
  RecordProperty("vector_isas_compared_with_scalar", compared);
  std::cout << "compared " << compared
            << " vector ISA(s) with scalar; the CPU has "
            << VectorIsaName(CpuVectorIsa()) << "\n";
}

INSTANTIATE_TEST_SUITE_P(Weights, BatchInvarianceTest,
                         ::testing::Values(Weights::kRandom,
                                           Weights::kPublished),
                         [](const ::testing::TestParamInfo<Weights>& info) {
                           return std::string(info.param == Weights::kRandom
                                                  ? "Random"
                                                  : "Published");
                         });

}  // namespace
}  // namespace mugl
