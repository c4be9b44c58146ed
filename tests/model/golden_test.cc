// The port against the published network: the reference vectors in
// golden-decode-seed1234.pt were made by the release's own code on
// model_199.pt. Both decode paths must reproduce every tensor within 1e-5.
#include <cmath>
#include <map>

#include "gtest/gtest.h"
#include "model/generator.h"
#include "model/importer.h"
#include "model/mugl_net.h"
#include "model/torch_file_reader.h"
#include "motion/kinematics.h"
#include "tests/common/shared_data.h"

namespace mugl {
namespace {

constexpr float kTolerance = 1e-5f;

class GoldenTest : public ::testing::TestWithParam<DecodePath> {
 protected:
  static void SetUpTestSuite() {
    if (!testing::HaveSharedFile("golden-decode-seed1234.pt") ||
        !testing::HaveSharedFile("model_199.pt")) {
      return;
    }
    auto checkpoint = ImportPublished(SourcesInDirectory(testing::SharedDir()));
    ASSERT_TRUE(checkpoint.ok()) << checkpoint.status();
    checkpoint_ = new Checkpoint(*std::move(checkpoint));
    auto golden =
        ReadTorchStateDict(testing::SharedFile("golden-decode-seed1234.pt"));
    ASSERT_TRUE(golden.ok()) << golden.status();
    golden_ = new std::map<std::string, torch::Tensor>();
    for (auto& [name, tensor] : *golden) (*golden_)[name] = tensor;
  }
  static void TearDownTestSuite() {
    delete checkpoint_;
    delete golden_;
    checkpoint_ = nullptr;
    golden_ = nullptr;
  }
  void SetUp() override {
    MUGL_SKIP_WITHOUT_SHARED("golden-decode-seed1234.pt");
    MUGL_SKIP_WITHOUT_SHARED("model_199.pt");
    ASSERT_NE(checkpoint_, nullptr);
  }

  static torch::Tensor Golden(const std::string& key) {
    auto it = golden_->find(key);
    EXPECT_NE(it, golden_->end()) << key;
    return it == golden_->end() ? torch::Tensor() : it->second.contiguous();
  }

  static float MaxAbsDiff(const std::vector<float>& ours,
                          const torch::Tensor& golden) {
    EXPECT_EQ(static_cast<int64_t>(ours.size()), golden.numel());
    torch::Tensor g = golden.to(torch::kFloat32).contiguous();
    const float* p = g.data_ptr<float>();
    float worst = 0;
    for (size_t i = 0; i < ours.size() && i < size_t(g.numel()); ++i) {
      worst = std::max(worst, std::fabs(ours[i] - p[i]));
    }
    return worst;
  }

  static Checkpoint* checkpoint_;
  static std::map<std::string, torch::Tensor>* golden_;
};

Checkpoint* GoldenTest::checkpoint_ = nullptr;
std::map<std::string, torch::Tensor>* GoldenTest::golden_ = nullptr;

TEST_P(GoldenTest, ReproducesEveryReferenceTensor) {
  auto generator = Generator::Create(*checkpoint_, {GetParam()});
  ASSERT_TRUE(generator.ok()) << generator.status();
  torch::Tensor z = Golden("z");
  torch::Tensor cls = Golden("cls");
  torch::Tensor views = Golden("view6d");
  const int n = z.size(0);
  ASSERT_EQ(n, 16);
  std::vector<int> class_ids(n);
  for (int i = 0; i < n; ++i) class_ids[i] = cls[i].item<int64_t>();

  auto raw =
      (*generator)
          ->DecodeRaw(
              absl::MakeConstSpan(z.data_ptr<float>(), z.numel()), class_ids,
              absl::MakeConstSpan(views.data_ptr<float>(), views.numel()));
  ASSERT_TRUE(raw.ok()) << raw.status();
  EXPECT_LE(MaxAbsDiff(raw->hidden, Golden("hidden")), kTolerance);
  EXPECT_LE(MaxAbsDiff(raw->seq, Golden("seq")), kTolerance);
  EXPECT_LE(MaxAbsDiff(raw->rot6d, Golden("rot6d")), kTolerance);
  EXPECT_LE(MaxAbsDiff(raw->root, Golden("root")), kTolerance);
  torch::Tensor lengths = Golden("lengths_thr0975");
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(raw->lengths[i], lengths[i].item<int64_t>()) << "sample " << i;
  }

  // Forward kinematics of each person, before the trajectory is added.
  const Skeleton& skeleton = (*generator)->skeleton();
  std::vector<float> joints[2];
  for (int p = 0; p < 2; ++p) joints[p].resize(n * 64 * 24 * 3);
  for (int i = 0; i < n; ++i) {
    for (int t = 0; t < 64; ++t) {
      for (int p = 0; p < 2; ++p) {
        ForwardKinematicsRot6d(skeleton,
                               raw->rot6d.data() + (i * 64 + t) * 288 + p * 144,
                               joints[p].data() + (i * 64 + t) * 72);
      }
    }
  }
  EXPECT_LE(MaxAbsDiff(joints[0], Golden("joints1")), kTolerance);
  EXPECT_LE(MaxAbsDiff(joints[1], Golden("joints2")), kTolerance);
}

TEST_P(GoldenTest, MotionsComposeKinematicsAndTrajectory) {
  auto generator = Generator::Create(*checkpoint_, {GetParam()});
  ASSERT_TRUE(generator.ok()) << generator.status();
  torch::Tensor z = Golden("z");
  torch::Tensor cls = Golden("cls");
  torch::Tensor root = Golden("root");
  torch::Tensor joints1 = Golden("joints1"), joints2 = Golden("joints2");
  torch::Tensor lengths = Golden("lengths_thr0975");
  // The golden views are camera 0's default viewpoint.
  torch::Tensor views = Golden("view6d");
  for (int k = 0; k < 6; ++k) {
    ASSERT_NEAR(views[0][k].item<float>(), checkpoint_->manifest.viewpoints[k],
                1e-7);
  }
  const int n = z.size(0);
  std::vector<int> class_ids(n);
  for (int i = 0; i < n; ++i) class_ids[i] = cls[i].item<int64_t>();
  auto motions =
      (*generator)
          ->DecodeLatents(absl::MakeConstSpan(z.data_ptr<float>(), z.numel()),
                          class_ids, 0, OutputOptions{});
  ASSERT_TRUE(motions.ok()) << motions.status();
  for (int i = 0; i < n; ++i) {
    const Motion& m = (*motions)[i];
    EXPECT_EQ(m.num_frames, lengths[i].item<int64_t>());
    EXPECT_EQ(m.num_people,
              checkpoint_->manifest.class_num_people[class_ids[i]]);
    for (int t = 0; t < m.num_frames; ++t) {
      for (int p = 0; p < m.num_people; ++p) {
        for (int j = 0; j < 24; ++j) {
          for (int k = 0; k < 3; ++k) {
            float expected =
                (p == 0 ? joints1 : joints2)[i][t][j][k].item<float>() +
                root[i][t][k].item<float>();
            if (p == 1) expected += root[i][t][3 + k].item<float>();
            ASSERT_NEAR(m.joints[((t * m.num_people + p) * 24 + j) * 3 + k],
                        expected, kTolerance)
                << "sample " << i << " frame " << t << " person " << p;
          }
        }
      }
    }
  }
}

TEST_P(GoldenTest, PriorMatchesReference) {
  MuglNet net;
  ASSERT_TRUE(net->LoadStateDict(checkpoint_->weights).ok());
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(
      torch::allclose(net->PriorMeans(), Golden("prior_mean"), 0, kTolerance));
  EXPECT_TRUE(torch::allclose(net->PriorVariances(), Golden("prior_var"), 0,
                              kTolerance));
}

INSTANTIATE_TEST_SUITE_P(Paths, GoldenTest,
                         ::testing::Values(DecodePath::kPlain,
                                           DecodePath::kFast),
                         [](const auto& info) {
                           return info.param == DecodePath::kFast
                                      ? std::string("Fast")
                                      : std::string("Plain");
                         });

}  // namespace
}  // namespace mugl
