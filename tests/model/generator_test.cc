#include "model/generator.h"

#include <cmath>

#include "gtest/gtest.h"
#include "model/checkpoint.h"
#include "model/importer.h"
#include "model/random_checkpoint.h"
#include "tests/common/shared_data.h"

namespace mugl {
namespace {

constexpr float kTolerance = 1e-5f;

// The published weights when present (the real distribution of lengths and
// poses), else a random network.
const Checkpoint& TestCheckpoint() {
  static const Checkpoint* checkpoint = [] {
    if (testing::HaveSharedFile("model_199.pt")) {
      auto imported = ImportPublished(SourcesInDirectory(testing::SharedDir()));
      if (imported.ok()) return new Checkpoint(*std::move(imported));
    }
    return new Checkpoint(
        *MakeRandomCheckpoint(SyntheticManifest("random-generator-test"), 11));
  }();
  return *checkpoint;
}

std::unique_ptr<Generator> MakeGenerator(DecodePath path = DecodePath::kFast) {
  auto generator = Generator::Create(TestCheckpoint(), {path});
  EXPECT_TRUE(generator.ok()) << generator.status();
  return *std::move(generator);
}

void ExpectSameMotion(const Motion& a, const Motion& b, float tolerance) {
  ASSERT_EQ(a.index, b.index);
  ASSERT_EQ(a.seed, b.seed);
  ASSERT_EQ(a.class_id, b.class_id);
  ASSERT_EQ(a.num_frames, b.num_frames);
  ASSERT_EQ(a.num_people, b.num_people);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  ASSERT_EQ(a.rotations.size(), b.rotations.size());
  for (size_t i = 0; i < a.joints.size(); ++i) {
    ASSERT_NEAR(a.joints[i], b.joints[i], tolerance) << "joint value " << i;
  }
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    ASSERT_NEAR(a.trajectory[i], b.trajectory[i], tolerance);
  }
  for (size_t i = 0; i < a.rotations.size(); ++i) {
    ASSERT_NEAR(a.rotations[i], b.rotations[i], tolerance);
  }
}

TEST(GeneratorTest, MoreMotionsWithTheSameSeedStartWithTheEarlierOnes) {
  auto generator = MakeGenerator();
  auto few = generator->GenerateRequest(3, 1234, 3, 0, {});
  auto many = generator->GenerateRequest(3, 1234, 20, 0, {});
  ASSERT_TRUE(few.ok() && many.ok());
  for (int i = 0; i < 3; ++i)
    ExpectSameMotion((*few)[i], (*many)[i], kTolerance);
}

TEST(GeneratorTest, AMotionDoesNotDependOnItsBatch) {
  auto generator = MakeGenerator();
  // One batch mixing three requests, against each motion alone.
  std::vector<MotionSpec> mixed;
  for (int i = 0; i < 12; ++i) {
    mixed.push_back(MotionSpec{i % 3 == 0 ? 50 : 7, i % 3,
                               uint64_t(100 + i % 3), i / 3, OutputOptions{}});
  }
  auto batch = generator->Generate(mixed);
  ASSERT_TRUE(batch.ok()) << batch.status();
  for (size_t i = 0; i < mixed.size(); ++i) {
    auto alone = generator->Generate({mixed[i]});
    ASSERT_TRUE(alone.ok());
    ExpectSameMotion((*batch)[i], (*alone)[0], kTolerance);
  }
}

// Every batch size and position a motion can take in the server's batches:
// 60 motions, each decoded alone and at one position of batches of 2 to 33
// mixed with other classes, seeds and indices.
TEST(GeneratorTest, AMotionDoesNotDependOnItsBatchSizeOrPosition) {
  auto generator = MakeGenerator();
  OutputOptions output;
  output.include_rotations = false;
  for (int t = 0; t < 60; ++t) {
    MotionSpec target{(t * 7) % 120, t % 3, uint64_t(26 + t), t % 4, output};
    auto alone = generator->Generate({target});
    ASSERT_TRUE(alone.ok()) << alone.status();
    for (int n : {2, 3, 7, 9, 17, 33}) {
      const int position = (t * 5) % n;
      std::vector<MotionSpec> batch;
      for (int i = 0; i < n; ++i) {
        batch.push_back(i == position
                            ? target
                            : MotionSpec{(i * 37 + t) % 120, i % 3,
                                         uint64_t(900 + i), i % 3, output});
      }
      auto motions = generator->Generate(batch);
      ASSERT_TRUE(motions.ok()) << motions.status();
      SCOPED_TRACE(::testing::Message() << "motion " << t << ", batch " << n
                                        << ", position " << position);
      ExpectSameMotion((*motions)[position], (*alone)[0], kTolerance);
    }
  }
}

TEST(GeneratorTest, ThreadCountDoesNotChangeMotions) {
  auto single = Generator::Create(TestCheckpoint(), {DecodePath::kFast, 1});
  auto triple = Generator::Create(TestCheckpoint(), {DecodePath::kFast, 3});
  ASSERT_TRUE(single.ok() && triple.ok());
  auto one = (*single)->GenerateRequest(55, 9, 33, 1, {});
  auto two = (*triple)->GenerateRequest(55, 9, 33, 1, {});
  ASSERT_TRUE(one.ok() && two.ok());
  for (int i = 0; i < 33; ++i)
    ExpectSameMotion((*one)[i], (*two)[i], kTolerance);
}

TEST(GeneratorTest, FastPathMatchesPlainPath) {
  auto fast = MakeGenerator(DecodePath::kFast);
  auto plain = MakeGenerator(DecodePath::kPlain);
  for (int cls : {0, 19, 56, 110}) {
    auto a = fast->GenerateRequest(cls, 77, 5, 0, {});
    auto b = plain->GenerateRequest(cls, 77, 5, 0, {});
    ASSERT_TRUE(a.ok() && b.ok());
    for (int i = 0; i < 5; ++i) ExpectSameMotion((*a)[i], (*b)[i], 2e-5f);
  }
}

TEST(GeneratorTest, SeedsViewpointsAndClassesMatter) {
  auto generator = MakeGenerator();
  auto base = generator->GenerateRequest(10, 1, 1, 0, {});
  auto other_seed = generator->GenerateRequest(10, 2, 1, 0, {});
  auto other_view = generator->GenerateRequest(10, 1, 1, 2, {});
  ASSERT_TRUE(base.ok() && other_seed.ok() && other_view.ok());
  EXPECT_NE((*base)[0].joints, (*other_seed)[0].joints);
  EXPECT_NE((*base)[0].joints, (*other_view)[0].joints);
}

TEST(GeneratorTest, PeoplePerClassAndShapes) {
  auto generator = MakeGenerator();
  const Manifest& manifest = generator->manifest();
  for (int cls : {0, 19, 49, 104, 105, 119}) {
    auto motions = generator->GenerateRequest(cls, 5, 2, 0, {});
    ASSERT_TRUE(motions.ok());
    for (const Motion& m : *motions) {
      EXPECT_EQ(m.num_people, manifest.class_num_people[cls]);
      EXPECT_GE(m.num_frames, 1);
      EXPECT_LE(m.num_frames, 64);
      EXPECT_FLOAT_EQ(m.fps, manifest.fps);
      EXPECT_EQ(m.joints.size(), size_t(m.num_frames) * m.num_people * 72);
      EXPECT_EQ(m.trajectory.size(), size_t(m.num_frames) * m.num_people * 3);
      EXPECT_EQ(m.rotations.size(), size_t(m.num_frames) * m.num_people * 96);
    }
  }
}

TEST(GeneratorTest, BonesKeepTheirRestLengths) {
  auto generator = MakeGenerator();
  const Skeleton& skeleton = generator->skeleton();
  OutputOptions upsampled;
  upsampled.upsample = true;
  for (const OutputOptions& options : {OutputOptions{}, upsampled}) {
    auto motions = generator->GenerateRequest(19, 3, 2, 0, options);
    ASSERT_TRUE(motions.ok());
    for (const Motion& m : *motions) {
      for (int slot = 0; slot < m.num_frames * m.num_people; ++slot) {
        const float* p = m.joints.data() + slot * 72;
        for (int j = 1; j < 24; ++j) {
          const int parent = skeleton.parents[j];
          float bone = 0, rest = 0;
          for (int k = 0; k < 3; ++k) {
            bone += std::pow(p[j * 3 + k] - p[parent * 3 + k], 2.0f);
            rest += std::pow(skeleton.offsets[j * 3 + k], 2.0f);
          }
          ASSERT_NEAR(std::sqrt(bone), std::sqrt(rest), 1e-5f);
        }
      }
    }
  }
}

TEST(GeneratorTest, OutputOptions) {
  auto generator = MakeGenerator();
  auto camera = generator->GenerateRequest(52, 8, 1, 0, {});
  ASSERT_TRUE(camera.ok());
  const Motion& c = (*camera)[0];

  OutputOptions no_rotations;
  no_rotations.include_rotations = false;
  auto bare = generator->GenerateRequest(52, 8, 1, 0, no_rotations);
  ASSERT_TRUE(bare.ok());
  EXPECT_TRUE((*bare)[0].rotations.empty());
  EXPECT_EQ((*bare)[0].joints, c.joints);

  OutputOptions y_up;
  y_up.frame = CoordinateFrame::kYUpCentered;
  auto turned = generator->GenerateRequest(52, 8, 1, 0, y_up);
  ASSERT_TRUE(turned.ok());
  const Motion& u = (*turned)[0];
  EXPECT_EQ(u.frame, CoordinateFrame::kYUpCentered);
  // Person 1's root at frame 0 is the origin; y and z are flipped.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(u.joints[k], 0.0f, 1e-6f);
  for (size_t i = 0; i < c.joints.size(); i += 3) {
    EXPECT_NEAR(u.joints[i], c.joints[i] - c.joints[0], 1e-5f);
    EXPECT_NEAR(u.joints[i + 1], -(c.joints[i + 1] - c.joints[1]), 1e-5f);
    EXPECT_NEAR(u.joints[i + 2], -(c.joints[i + 2] - c.joints[2]), 1e-5f);
  }

  OutputOptions up;
  up.upsample = true;
  auto fine = generator->GenerateRequest(52, 8, 1, 0, up);
  ASSERT_TRUE(fine.ok());
  const Motion& f = (*fine)[0];
  EXPECT_EQ(f.num_frames, (c.num_frames - 1) * 4 + 1);
  EXPECT_FLOAT_EQ(f.fps, c.fps * 4);
  const size_t frame_values = size_t(c.num_people) * 72;
  for (int t = 0; t < c.num_frames; ++t) {
    for (size_t k = 0; k < frame_values; ++k) {
      ASSERT_NEAR(f.joints[t * 4 * frame_values + k],
                  c.joints[t * frame_values + k], 1e-5f);
    }
  }
}

TEST(GeneratorTest, InvalidSpecsAreRefusedWithTheField) {
  auto generator = MakeGenerator();
  auto bad_class = generator->GenerateRequest(120, 1, 1, 0, {});
  EXPECT_EQ(bad_class.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_class.status().message().find("class_id"), std::string::npos);
  auto bad_view = generator->GenerateRequest(1, 1, 1, 3, {});
  EXPECT_NE(bad_view.status().message().find("viewpoint"), std::string::npos);
  auto negative = generator->GenerateRequest(-1, 1, 1, 0, {});
  EXPECT_FALSE(negative.ok());
  std::vector<float> latents(352 * 2);
  std::vector<int> classes = {1};
  EXPECT_FALSE(generator->DecodeLatents(latents, classes, 0, {}).ok());
}

TEST(GeneratorTest, LoadReadsANativeCheckpoint) {
  const std::string path = ::testing::TempDir() + "/generator_test.mugl";
  ASSERT_TRUE(WriteCheckpoint(path, TestCheckpoint()).ok());
  auto loaded = Generator::Load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ((*loaded)->content_checksum(), ContentChecksum(TestCheckpoint()));
  auto a = (*loaded)->GenerateRequest(4, 4, 2, 0, {});
  auto b = MakeGenerator()->GenerateRequest(4, 4, 2, 0, {});
  ASSERT_TRUE(a.ok() && b.ok());
  ExpectSameMotion((*a)[1], (*b)[1], 0.0f);
  EXPECT_EQ(Generator::Load("/nonexistent.mugl").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace mugl
