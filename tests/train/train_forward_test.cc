// The training-speed paths agree with the reference ones: the fast
// forward with MuglNet's modules (outputs, every parameter's gradient, the
// BatchNorm running statistics), the fused kinematics with
// ForwardKinematicsTorch, the matrix-product KL with the direct formula, and
// our Adam with torch::optim::Adam.
#include "train/train_forward.h"

#include <gtest/gtest.h>

#include "model/kinematics_torch.h"
#include "model/rotation_torch.h"
#include "motion/kinematics.h"
#include "train/loss.h"
#include "train/pose_loss.h"
#include "train/train_adam.h"
#include "train/train_kinematics.h"

namespace mugl {
namespace {

constexpr double kTol = 1e-5;

void ExpectClose(const torch::Tensor& a, const torch::Tensor& b,
                 const std::string& what, double tol = kTol) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  const double scale = std::max(1.0, b.abs().max().item<double>());
  const double diff = (a - b).abs().max().item<double>();
  EXPECT_LE(diff, tol * scale) << what;
}

struct Inputs {
  torch::Tensor x, y, v, root, seq, eps;
};

// In double precision, so that the comparison sees the math and not float
// rounding (several gradients, e.g. of a bias feeding a training-mode
// BatchNorm, are exactly zero in exact arithmetic and rounding noise in
// float).
constexpr auto kDouble = torch::kFloat64;

Inputs MakeInputs(int n) {
  torch::manual_seed(11);
  Inputs in;
  in.x = torch::randn({n, 64, 288}, kDouble);
  in.y = torch::one_hot(torch::randint(0, 120, {n}, torch::kInt64), 120)
             .to(kDouble);
  in.v = in.x.select(1, 0).slice(1, 0, 6).contiguous();
  in.root = torch::randn({n, 64, 6}, kDouble) * 0.3;
  in.seq = torch::rand({n, 64, 1}, kDouble);
  in.eps = torch::randn({n, 352}, kDouble);
  return in;
}

// Two networks with the same weights (random, with non-trivial BatchNorm
// parameters and running statistics).
std::pair<MuglNet, MuglNet> TwinNets() {
  torch::manual_seed(5);
  MuglNet a, b;
  {
    torch::NoGradGuard no_grad;
    for (auto& p : a->named_parameters()) {
      if (p.key().find(".bn") != std::string::npos ||
          p.key().find("bn1") != std::string::npos ||
          p.key().find("bn2") != std::string::npos) {
        p.value().uniform_(0.5, 1.5);
      }
    }
    for (auto& buffer : a->named_buffers()) {
      if (buffer.key().find("running_var") != std::string::npos) {
        buffer.value().uniform_(0.5, 2.0);
      }
    }
    a->z_pre.mul_(0.05);
  }
  EXPECT_TRUE(b->LoadStateDict(a->ExportStateDict()).ok());
  a->to(kDouble);
  b->to(kDouble);
  return {a, b};
}

torch::Tensor Objective(MuglNet& net, const Inputs& in, bool fast) {
  EncoderOutput e = fast ? FastEncode(*net, in.x, in.y, in.v, in.root, in.seq)
                         : net->Encode(in.x, in.y, in.v, in.root, in.seq);
  torch::Tensor z = e.mean + e.variance.sqrt() * in.eps;
  DecoderOutput d =
      fast ? FastDecode(*net, z, in.y, in.v) : net->Decode(z, in.y, in.v);
  // A fixed random projection of every output, so every gradient matters.
  torch::manual_seed(3);
  return (d.rot6d * torch::randn_like(d.rot6d)).sum() +
         (d.root * torch::randn_like(d.root)).sum() +
         (d.seq * torch::randn_like(d.seq)).sum() + e.variance.sum() * 0.1;
}

TEST(TrainForwardTest, MatchesTheModulesInTrainingMode) {
  auto [ref, fast] = TwinNets();
  ref->train();
  fast->train();
  Inputs in = MakeInputs(6);
  torch::Tensor a = Objective(ref, in, false);
  torch::Tensor b = Objective(fast, in, true);
  ExpectClose(b, a, "objective");
  a.backward();
  b.backward();
  auto ref_params = ref->named_parameters();
  auto fast_params = fast->named_parameters();
  int compared = 0;
  for (const auto& item : ref_params) {
    const torch::Tensor& g = item.value().grad();
    const torch::Tensor& h = fast_params[item.key()].grad();
    ASSERT_EQ(g.defined(), h.defined()) << item.key();
    if (!g.defined()) continue;
    ExpectClose(h, g, "grad of " + item.key());
    ++compared;
  }
  EXPECT_GT(compared, 100);
  auto fast_buffers = fast->named_buffers();
  for (const auto& item : ref->named_buffers()) {
    if (item.value().is_floating_point()) {
      ExpectClose(fast_buffers[item.key()], item.value(), item.key());
    } else {
      EXPECT_TRUE(torch::equal(fast_buffers[item.key()], item.value()))
          << item.key();
    }
  }
}

TEST(TrainForwardTest, OneChannelBlocksMatchExactlyEnough) {
  auto [ref, fast] = TwinNets();
  ref->train();
  fast->train();
  torch::manual_seed(2);
  torch::Tensor x =
      torch::randn({300, 1, 44, 2}, torch::dtype(kDouble).requires_grad(true));
  torch::Tensor x2 = x.detach().clone().requires_grad_();
  torch::Tensor a = ref->conv1->forward(x);
  torch::Tensor b = OneChannelBlock1x1(*fast->conv1, x2);
  ExpectClose(b, a, "conv1 block");
  torch::Tensor w = torch::randn_like(a);
  (a * w).sum().backward();
  (b * w).sum().backward();
  ExpectClose(x2.grad(), x.grad(), "conv1 input grad");
  ExpectClose(fast->conv1->conv1->weight.grad(),
              ref->conv1->conv1->weight.grad(), "conv1 weight grad");

  torch::Tensor images = torch::randn({300, 1, 48, 6}, kDouble);
  torch::Tensor c = ref->encoder1->forward(images);
  torch::Tensor d = OneChannelBlock5x5(*fast->encoder1, images);
  ExpectClose(d, c, "encoder1 block");
  torch::Tensor u = torch::randn_like(c);
  (c * u).sum().backward();
  (d * u).sum().backward();
  ExpectClose(fast->encoder1->conv1->weight.grad(),
              ref->encoder1->conv1->weight.grad(), "encoder1 conv1 grad");
  ExpectClose(fast->encoder1->shortcut->conv->weight.grad(),
              ref->encoder1->shortcut->conv->weight.grad(),
              "encoder1 shortcut grad");
  ExpectClose(fast->encoder1->bn1->running_mean,
              ref->encoder1->bn1->running_mean, "running mean");
  ExpectClose(fast->encoder1->bn1->running_var, ref->encoder1->bn1->running_var,
              "running var");
}

TEST(TrainForwardTest, MatchesTheModulesInEvalMode) {
  auto [ref, fast] = TwinNets();
  ref->eval();
  fast->eval();
  Inputs in = MakeInputs(3);
  torch::NoGradGuard no_grad;
  ExpectClose(Objective(fast, in, true), Objective(ref, in, false), "eval");
}

// Both people's positions by the published tensor operations: rot6d (B, T,
// 288), rest (B, 144) -> (B, T, 144).
torch::Tensor ReferencePositions(const torch::Tensor& rot6d,
                                 const torch::Tensor& rest) {
  const int64_t b = rot6d.size(0), t = rot6d.size(1);
  const std::vector<int> parents(kMuglParents, kMuglParents + 24);
  return ForwardKinematicsTorch(
             Rot6dToRotmatTorch(rot6d.reshape({b * t * 2, 24, 6})),
             rest.reshape({b, 1, 2, 24, 3})
                 .expand({b, t, 2, 24, 3})
                 .reshape({b * t * 2, 24, 3}),
             parents)
      .reshape({b, t, 144});
}

// Rot6dForwardKinematics against ReferencePositions: positions and the
// gradient of a random projection, within 1e-5 (double) or 1e-4 (float).
void ExpectKinematicsMatchTheReference(const torch::Tensor& rot6d_values,
                                       const torch::Tensor& rest) {
  const std::vector<int> parents(kMuglParents, kMuglParents + 24);
  torch::Tensor r1 = rot6d_values.detach().clone().requires_grad_();
  torch::Tensor r2 = rot6d_values.detach().clone().requires_grad_();
  torch::Tensor a = ReferencePositions(r1, rest);
  torch::Tensor b = Rot6dForwardKinematics(r2, rest, parents);
  const double tol = rot6d_values.scalar_type() == kDouble ? kTol : 1e-4;
  ExpectClose(b, a, "positions", tol);
  torch::Tensor w = torch::randn_like(a);
  (a * w).sum().backward();
  (b * w).sum().backward();
  ExpectClose(r2.grad(), r1.grad(), "gradient", tol);
}

TEST(TrainKinematicsTest, MatchesTheReferenceAndItsGradient) {
  // Both people of 5 samples x 10 frames, in double (the tolerance of this
  // file) and in float (what training runs), against the tensor operations.
  for (const auto dtype : {kDouble, torch::kFloat32}) {
    torch::manual_seed(4);
    ExpectKinematicsMatchTheReference(torch::randn({5, 10, 288}, dtype),
                                      torch::randn({5, 144}, dtype));
  }
}

TEST(TrainKinematicsTest, DegenerateColumnsFollowTheClampedGradient) {
  // A zero first column and a second column parallel to the first: both
  // norms are clamped to eps, as F.normalize does. In double (frames one
  // by one) and float (eight frames at a time: 2 samples x 4 frames x 2
  // people), the degenerate joints in different lanes.
  for (const auto dtype : {kDouble, torch::kFloat32}) {
    torch::manual_seed(5);
    torch::Tensor rot6d = torch::randn({2, 4, 288}, dtype);
    rot6d.index_put_({0, 0, torch::indexing::Slice(0, 6)},
                     torch::tensor({0.0, 0.3, 0.0, 0.2, 0.0, 0.1}, dtype));
    rot6d.index_put_({0, 1, torch::indexing::Slice(6, 12)},
                     torch::tensor({1.0, 2.0, 0.5, 1.0, 0.25, 0.5}, dtype));
    rot6d.index_put_({1, 3, torch::indexing::Slice(150, 156)},
                     torch::tensor({0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, dtype));
    // Float gradients through a clamped norm are scaled by 1 / eps = 1e6:
    // the same relative tolerance.
    ExpectKinematicsMatchTheReference(rot6d, torch::randn({2, 144}, dtype));
  }
}

TEST(LossTest, FusedPoseTermsMatchThePublishedOperations) {
  // Masks as the data has them: valid prefixes of varying length, person 2
  // all 0 for some samples; two of five samples in leg classes.
  torch::manual_seed(12);
  const int64_t n = 5, t = 64;
  LossTargets targets;
  targets.rot6d = torch::randn({n, t, 288}, kDouble);
  targets.mean_pose = torch::randn({n, 144}, kDouble) * 0.2;
  targets.positions = PositionsFromRot6d(targets.rot6d, targets.mean_pose);
  targets.mask = torch::zeros({n, t, 144}, kDouble);
  for (int64_t i = 0; i < n; ++i) {
    const int64_t length = 10 + 11 * i;
    targets.mask.index_put_(
        {i, torch::indexing::Slice(0, length), torch::indexing::Slice(0, 72)},
        1.0);
    if (i % 2 == 0) {
      targets.mask.index_put_({i, torch::indexing::Slice(0, length),
                               torch::indexing::Slice(72, 144)},
                              1.0);
    }
  }
  targets.labels = torch::tensor({56, 3, 101, 7, 19}, torch::kInt64);
  targets.root = torch::randn({n, t, 6}, kDouble);
  targets.seq = torch::rand({n, t, 1}, kDouble);
  torch::Tensor base = targets.rot6d + 0.3 * torch::randn({n, t, 288}, kDouble);
  torch::Tensor root = torch::randn({n, t, 6}, kDouble);
  torch::Tensor seq = torch::rand({n, t, 1}, kDouble);
  torch::Tensor kl = torch::tensor(0.5, kDouble);
  torch::Tensor a = base.clone().requires_grad_();
  torch::Tensor b = base.clone().requires_grad_();
  LossWeights published;
  published.reference_kinematics = true;
  LossTerms la = MuglLoss(a, root, seq, kl, targets, published, 0.1);
  LossTerms lb = MuglLoss(b, root, seq, kl, targets, LossWeights{}, 0.1);
  ExpectClose(lb.l3d, la.l3d, "L_3d");
  ExpectClose(lb.l6d, la.l6d, "L_6d");
  ExpectClose(lb.leg, la.leg, "L_leg");
  EXPECT_GT(la.leg.item<double>(), 0.0);
  ExpectClose(lb.total, la.total, "total");
  la.total.backward();
  lb.total.backward();
  ExpectClose(b.grad(), a.grad(), "gradient");
}

TEST(LossTest, FusedPoseTermsGiveNoGradientWhereThePredictionIsExact) {
  // |e| has gradient 0 at e = 0, as LibTorch's abs: exact predictions
  // (both people, all frames) get none, the others +-m / normaliser.
  torch::manual_seed(13);
  torch::Tensor target_r = torch::randn({2, 3, 288}, kDouble);
  torch::Tensor target_p = torch::randn({2, 3, 144}, kDouble);
  torch::Tensor r = target_r.clone();
  r.index_put_({1}, r.index({1}) + 0.5);
  r.requires_grad_();
  torch::Tensor p = target_p.clone().requires_grad_();
  torch::Tensor mask = torch::ones({2, 3, 144}, kDouble);
  PoseLossNormalizers normalizers;  // this batch's mask sums, 2 samples
  normalizers.mask_p1 = normalizers.mask_p2 = 2 * 3 * 72;
  normalizers.batch = 2;
  torch::Tensor terms =
      PoseLossTerms(r, p, target_r, target_p, mask, torch::zeros({2}, kDouble),
                    {1, 2}, normalizers);
  EXPECT_NEAR(terms[0].item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(terms[1].item<double>(), 0.5 * 864 / (2 * 864 + 1e-7), 1e-9);
  terms.sum().backward();
  EXPECT_EQ(p.grad().abs().max().item<double>(), 0.0);
  EXPECT_EQ(r.grad().index({0}).abs().max().item<double>(), 0.0);
  EXPECT_NEAR(r.grad().index({1}).min().item<double>(), 1.0 / (2 * 864 + 1e-7),
              1e-12);
}

TEST(LossTest, MixtureKlMatchesTheDirectFormula) {
  torch::manual_seed(9);
  torch::Tensor z = torch::randn({7, 352});
  torch::Tensor mean = torch::randn({7, 352});
  torch::Tensor var = torch::rand({7, 352}) + 0.2;
  torch::Tensor pm = torch::randn({120, 352}) * 0.5;
  torch::Tensor pv = torch::rand({120, 352}) + 0.3;
  torch::Tensor direct =
      (LogNormal(z, mean, var) -
       (torch::logsumexp(
            LogNormal(z.unsqueeze(1), pm.unsqueeze(0), pv.unsqueeze(0)), 1) -
        std::log(120.0)))
          .mean();
  ExpectClose(MixtureKl(z, mean, var, pm, pv), direct, "KL", 1e-5);
}

TEST(LossTest, MaskedTermsAndLegClasses) {
  torch::manual_seed(1);
  LossTargets t;
  const int b = 2;
  t.rot6d = torch::zeros({b, 64, 288});
  t.mask = torch::zeros({b, 64, 144});
  t.mask.slice(1, 0, 10).fill_(1.0);  // 10 valid frames, both people
  t.labels = torch::tensor({56, 3}, torch::kInt64);
  t.root = torch::zeros({b, 64, 6});
  t.seq = torch::zeros({b, 64, 1});
  t.mean_pose = torch::randn({b, 144});
  torch::Tensor pred = torch::full({b, 64, 288}, 0.5);
  t.positions = PositionsFromRot6d(pred, t.mean_pose);  // no 3-D error
  torch::Tensor root = torch::full({b, 64, 6}, 2.0);
  torch::Tensor seq = torch::full({b, 64, 1}, 0.25);
  LossTerms l =
      MuglLoss(pred, root, seq, torch::tensor(3.0), t, LossWeights{}, 0.1);
  EXPECT_NEAR(l.l3d.item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(l.l6d.item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(l.leg.item<double>(), 0.25, 1e-6);  // one of two is a leg class
  EXPECT_NEAR(l.root.item<double>(), 2.0, 1e-6);
  EXPECT_NEAR(l.seq.item<double>(), 0.25, 1e-6);
  EXPECT_NEAR(l.total.item<double>(),
              10 * (0 + 10 * 0.5 + 30 * 0.25) + 0.1 * 3 + 2 + 2 * 0.25, 1e-4);
}

TEST(AdamTest, MatchesTorchAdamWithWeightDecay) {
  torch::manual_seed(8);
  torch::Tensor p1 = torch::randn({5, 3}, torch::requires_grad());
  torch::Tensor p2 = p1.detach().clone().requires_grad_();
  torch::optim::Adam reference(
      {p1}, torch::optim::AdamOptions(0.015).weight_decay(0.001));
  AdamOptimizer ours({{"p", p2}}, AdamConfig{});
  for (int step = 0; step < 5; ++step) {
    torch::Tensor target = torch::randn({5, 3});
    reference.zero_grad();
    (p1 - target).pow(2).sum().backward();
    reference.step();
    ours.ZeroGrad();
    (p2 - target).pow(2).sum().backward();
    ours.Step(0.015);
  }
  ExpectClose(p2, p1, "parameters", 1e-6);
  // Export and import restore the state.
  AdamOptimizer copy({{"p", p2}}, AdamConfig{});
  ASSERT_TRUE(copy.ImportState(ours.ExportState()).ok());
  EXPECT_EQ(copy.steps(), 5);
  EXPECT_FALSE(copy.ImportState({}).ok());
}

}  // namespace
}  // namespace mugl
