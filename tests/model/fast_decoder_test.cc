#include "model/fast_decoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "gtest/gtest.h"
#include "model/fast_math.h"
#include "model/mugl_net.h"

namespace mugl {
namespace {

// A network with LibTorch's default initialisation and random BatchNorm
// affine parameters and statistics, so that every folding is exercised.
MuglNet RandomNet(int seed) {
  torch::manual_seed(seed);
  MuglNet net;
  torch::NoGradGuard no_grad;
  for (auto& p : net->named_parameters()) {
    if (p.key().find("bn") == std::string::npos) continue;
    if (p.key().find("weight") != std::string::npos) {
      p.value().uniform_(0.5, 1.5);
    } else {
      p.value().normal_(0.0, 0.2);
    }
  }
  for (auto& b : net->named_buffers()) {
    if (b.key().find("running_var") != std::string::npos) {
      b.value().uniform_(0.5, 2.0);
    } else if (b.key().find("running_mean") != std::string::npos) {
      b.value().normal_(0.0, 0.2);
    }
  }
  net->eval();
  return net;
}

float MaxAbsDiff(const float* a, const torch::Tensor& b) {
  torch::Tensor c = b.contiguous();
  const float* p = c.data_ptr<float>();
  float worst = 0;
  for (int64_t i = 0; i < c.numel(); ++i) {
    worst = std::max(worst, std::fabs(a[i] - p[i]));
  }
  return worst;
}

TEST(FastMathTest, ExpMatchesStdExp) {
  for (float x = -87.0f; x <= 88.0f; x += 0.013f) {
    const float expected = std::exp(x);
    EXPECT_NEAR(FastExp(x), expected, 4e-7f * expected) << x;
  }
}

TEST(FastMathTest, SigmoidSaturatesCleanly) {
  EXPECT_EQ(FastSigmoid(200.0f), 1.0f);
  EXPECT_NEAR(FastSigmoid(-200.0f), 0.0f, 1e-30f);
  EXPECT_NEAR(FastSigmoid(0.0f), 0.5f, 1e-7f);
}

class FastDecoderTest : public ::testing::TestWithParam<int> {};

TEST_P(FastDecoderTest, MatchesThePlainPath) {
  const int n = GetParam();
  MuglNet net = RandomNet(n);
  auto fast = FastDecoder::Create(*net);
  ASSERT_TRUE(fast.ok()) << fast.status();

  torch::manual_seed(100 + n);
  torch::Tensor z = torch::randn({n, 352});
  torch::Tensor cls = torch::randint(0, 120, {n}, torch::kInt64);
  torch::Tensor v = torch::randn({n, 6});
  torch::Tensor y = torch::one_hot(cls, 120).to(torch::kFloat32);
  DecoderOutput plain;
  {
    torch::NoGradGuard no_grad;
    plain = net->Decode(z, y, v);
  }

  std::vector<int> class_ids(n);
  for (int i = 0; i < n; ++i) class_ids[i] = cls[i].item<int64_t>();
  std::vector<float> hidden(n * 352), seq(n * 64), rot6d(n * 64 * 288),
      root(n * 64 * 6);
  DecoderWorkspace ws;
  (*fast)->Decode(n, z.data_ptr<float>(), class_ids.data(), v.data_ptr<float>(),
                  hidden.data(), seq.data(), rot6d.data(), root.data(), &ws);

  // Relative to the outputs' scale: float32 sums in another order.
  auto tolerance = [](const torch::Tensor& t) {
    return 1e-5f * std::max(1.0f, t.abs().max().item<float>());
  };
  EXPECT_LE(MaxAbsDiff(hidden.data(), plain.hidden), tolerance(plain.hidden));
  EXPECT_LE(MaxAbsDiff(seq.data(), plain.seq), 1e-5f);
  EXPECT_LE(MaxAbsDiff(rot6d.data(), plain.rot6d), tolerance(plain.rot6d));
  EXPECT_LE(MaxAbsDiff(root.data(), plain.root), tolerance(plain.root));
}

INSTANTIATE_TEST_SUITE_P(BatchSizes, FastDecoderTest,
                         ::testing::Values(1, 3, 8, 17));

TEST(FastDecoderBatchTest, AMotionDoesNotDependOnItsBatch) {
  MuglNet net = RandomNet(7);
  auto fast = FastDecoder::Create(*net);
  ASSERT_TRUE(fast.ok());
  const int n = 21;
  torch::manual_seed(3);
  torch::Tensor z = torch::randn({n, 352});
  torch::Tensor v = torch::randn({n, 6});
  std::vector<int> cls(n);
  for (int i = 0; i < n; ++i) cls[i] = (i * 37) % 120;
  std::vector<float> rot_all(n * 64 * 288), root_all(n * 64 * 6);
  DecoderWorkspace ws;
  (*fast)->Decode(n, z.data_ptr<float>(), cls.data(), v.data_ptr<float>(),
                  nullptr, nullptr, rot_all.data(), root_all.data(), &ws);
  for (int i : {0, 9, 20}) {
    std::vector<float> rot(64 * 288), root(64 * 6);
    (*fast)->Decode(1, z.data_ptr<float>() + i * 352, &cls[i],
                    v.data_ptr<float>() + i * 6, nullptr, nullptr, rot.data(),
                    root.data(), &ws);
    for (int k = 0; k < 64 * 288; ++k) {
      ASSERT_NEAR(rot[k], rot_all[i * 64 * 288 + k], 1e-5f) << i;
    }
    for (int k = 0; k < 64 * 6; ++k) {
      ASSERT_NEAR(root[k], root_all[i * 64 * 6 + k], 1e-5f) << i;
    }
  }
}

// With a frame limit, each motion's first L frames are those of the full
// decode, L is the length its curve gives, and the frames from L on are not
// touched. The threshold is chosen from the curves so the lengths differ
// within each micro-batch.
TEST(FastDecoderFrameLimitTest, WritesEachMotionsOwnFramesOnly) {
  MuglNet net = RandomNet(11);
  auto fast = FastDecoder::Create(*net);
  ASSERT_TRUE(fast.ok());
  const int n = 19;  // two full micro-batches and a partial one
  torch::manual_seed(5);
  torch::Tensor z = torch::randn({n, 352}) * 3;
  torch::Tensor v = torch::randn({n, 6});
  std::vector<int> cls(n);
  for (int i = 0; i < n; ++i) cls[i] = (i * 53) % 120;
  std::vector<float> seq(n * 64), rot_all(n * 64 * 288), root_all(n * 64 * 6);
  DecoderWorkspace ws;
  (*fast)->Decode(n, z.data_ptr<float>(), cls.data(), v.data_ptr<float>(),
                  nullptr, seq.data(), rot_all.data(), root_all.data(), &ws);

  // A threshold at each curve's own value at a frame spread over 1..64:
  // its median over the motions gives lengths on both sides of it.
  std::vector<float> at_frame(n);
  for (int i = 0; i < n; ++i) at_frame[i] = seq[i * 64 + (i * 7) % 64];
  std::nth_element(at_frame.begin(), at_frame.begin() + n / 2, at_frame.end());
  const float threshold = at_frame[n / 2];
  std::vector<int> want(n);
  for (int i = 0; i < n; ++i) {
    want[i] = LengthFromCurve(seq.data() + i * 64, 64, threshold);
  }
  ASSERT_GT(*std::max_element(want.begin(), want.end()),
            *std::min_element(want.begin(), want.end()))
      << "the test needs lengths that differ";

  constexpr float kUntouched = 12345.0f;
  std::vector<float> rot(n * 64 * 288, kUntouched),
      root(n * 64 * 6, kUntouched);
  std::vector<int> lengths(n, -1);
  FastDecoder::FrameLimit limit{threshold, lengths.data()};
  (*fast)->Decode(n, z.data_ptr<float>(), cls.data(), v.data_ptr<float>(),
                  nullptr, nullptr, rot.data(), root.data(), &ws, &limit);
  // Frames < L of motion i match the full decode; the rest are untouched.
  auto expect_frames = [&](const std::vector<float>& got,
                           const std::vector<float>& full, int width, int i) {
    for (int t = 0; t < 64; ++t) {
      for (int k = 0; k < width; ++k) {
        const size_t at = (static_cast<size_t>(i) * 64 + t) * width + k;
        if (t < want[i]) {
          ASSERT_NEAR(got[at], full[at],
                      1e-5f * std::max(1.0f, std::fabs(full[at])))
              << "motion " << i << " frame " << t;
        } else {
          ASSERT_EQ(got[at], kUntouched) << "motion " << i << " frame " << t;
        }
      }
    }
  };
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(lengths[i], want[i]) << "motion " << i;
    ASSERT_NO_FATAL_FAILURE(expect_frames(rot, rot_all, 288, i));
    ASSERT_NO_FATAL_FAILURE(expect_frames(root, root_all, 6, i));
  }
}

// The workspace holds scratch only: a workspace already used, with a frame
// limit and a larger batch, gives the same bytes as a fresh one.
TEST(FastDecoderWorkspaceTest, AReusedWorkspaceGivesTheSameBytes) {
  MuglNet net = RandomNet(13);
  auto fast = FastDecoder::Create(*net);
  ASSERT_TRUE(fast.ok());
  const int n = 11;
  torch::manual_seed(9);
  torch::Tensor z = torch::randn({n, 352}) * 3;
  torch::Tensor v = torch::randn({n, 6});
  std::vector<int> cls(n);
  for (int i = 0; i < n; ++i) cls[i] = (i * 29) % 120;
  auto decode = [&](DecoderWorkspace* ws, std::vector<float>* hidden,
                    std::vector<float>* seq, std::vector<float>* rot,
                    std::vector<float>* root) {
    hidden->assign(n * 352, 0.0f);
    seq->assign(n * 64, 0.0f);
    rot->assign(n * 64 * 288, 0.0f);
    root->assign(n * 64 * 6, 0.0f);
    (*fast)->Decode(n, z.data_ptr<float>(), cls.data(), v.data_ptr<float>(),
                    hidden->data(), seq->data(), rot->data(), root->data(), ws);
  };
  std::vector<float> hidden, seq, rot, root;
  DecoderWorkspace fresh;
  decode(&fresh, &hidden, &seq, &rot, &root);

  DecoderWorkspace used;
  {
    const int big = 2 * n;
    torch::Tensor z2 = torch::randn({big, 352});
    torch::Tensor v2 = torch::randn({big, 6});
    std::vector<int> cls2(big, 5), lengths(big);
    std::vector<float> rot2(big * 64 * 288), root2(big * 64 * 6);
    FastDecoder::FrameLimit limit{0.5f, lengths.data()};
    (*fast)->Decode(big, z2.data_ptr<float>(), cls2.data(),
                    v2.data_ptr<float>(), nullptr, nullptr, rot2.data(),
                    root2.data(), &used, &limit);
  }
  std::vector<float> hidden2, seq2, rot2, root2;
  decode(&used, &hidden2, &seq2, &rot2, &root2);
  auto same_bytes = [](const std::vector<float>& a,
                       const std::vector<float>& b) {
    return a.size() == b.size() &&
           std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  EXPECT_TRUE(same_bytes(hidden, hidden2));
  EXPECT_TRUE(same_bytes(seq, seq2));
  EXPECT_TRUE(same_bytes(rot, rot2));
  EXPECT_TRUE(same_bytes(root, root2));
}

}  // namespace
}  // namespace mugl
