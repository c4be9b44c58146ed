#include "train/loss.h"

#include <cmath>

#include "model/kinematics_torch.h"
#include "model/rotation_torch.h"
#include "motion/kinematics.h"
#include "train/pose_loss.h"
#include "train/stage_timer.h"
#include "train/train_kinematics.h"

namespace mugl {
namespace {

constexpr double kMaskEps = 1e-7;  // the published 10e-8
constexpr int kJoints = 24;

torch::Tensor MaskedShare(const torch::Tensor& error, const torch::Tensor& m,
                          double global_mask) {
  return (error.abs() * m).sum() / (global_mask + kMaskEps);
}

// The terms of one rank's shard of a global batch (LossDenominators); the
// same formulas as MuglLoss below, with global denominators.
}  // namespace

LossDenominators LocalLossDenominators(const LossTargets& targets) {
  torch::NoGradGuard no_grad;
  const torch::Tensor m = targets.mask.to(torch::kFloat64);
  LossDenominators d;
  d.mask_person1 = m.slice(2, 0, 72).sum().item<double>();
  d.mask_person2 = m.slice(2, 72, 144).sum().item<double>();
  d.mask_root = m.slice(2, 0, 6).sum().item<double>();
  d.samples = static_cast<double>(targets.mask.size(0));
  return d;
}

torch::Tensor PositionsFromRot6d(const torch::Tensor& rot6d,
                                 const torch::Tensor& mean_pose,
                                 bool reference_kinematics) {
  const int64_t b = rot6d.size(0), t = rot6d.size(1);
  const std::vector<int> parents(kMuglParents, kMuglParents + kMuglNumJoints);
  ScopedStageTimer timer("loss: 6-D to matrices and kinematics");
  if (!reference_kinematics) {
    return Rot6dForwardKinematics(rot6d, mean_pose, parents);
  }
  // Both people at once: (B, T, 2, 24) frames of joints.
  torch::Tensor rotmats =
      Rot6dToRotmatTorch(rot6d.reshape({b * t * 2, kJoints, 6}));
  torch::Tensor rest = mean_pose.reshape({b, 1, 2, kJoints, 3})
                           .expand({b, t, 2, kJoints, 3})
                           .reshape({b * t * 2, kJoints, 3});
  return ForwardKinematicsTorch(rotmats, rest, parents).reshape({b, t, 144});
}

torch::Tensor LogNormal(const torch::Tensor& z, const torch::Tensor& mean,
                        const torch::Tensor& var) {
  const double constant = -0.5 * z.size(-1) * std::log(2.0 * M_PI);
  return constant - 0.5 * var.log().sum(-1) -
         0.5 * ((z - mean).pow(2) / var).sum(-1);
}

torch::Tensor MixtureKlDirect(const torch::Tensor& z, const torch::Tensor& mean,
                              const torch::Tensor& var,
                              const torch::Tensor& prior_means,
                              const torch::Tensor& prior_vars) {
  torch::Tensor log_p =
      torch::logsumexp(LogNormal(z.unsqueeze(1), prior_means.unsqueeze(0),
                                 prior_vars.unsqueeze(0)),
                       1) -
      std::log(static_cast<double>(prior_means.size(0)));
  return (LogNormal(z, mean, var) - log_p).mean();
}

torch::Tensor MixtureKl(const torch::Tensor& z, const torch::Tensor& mean,
                        const torch::Tensor& var,
                        const torch::Tensor& prior_means,
                        const torch::Tensor& prior_vars) {
  torch::Tensor log_q = LogNormal(z, mean, var);  // (B)
  // log N(z; m_k, v_k) for every sample and component, (B, K), expanded as
  // sum(z^2 / v_k) - 2 sum(z m_k / v_k) + sum(m_k^2 / v_k) so that it is
  // three small matrix products; in double, since the three sums cancel.
  const torch::Tensor zd = z.to(torch::kFloat64);
  const torch::Tensor inv = prior_vars.to(torch::kFloat64).reciprocal();
  const torch::Tensor md = prior_means.to(torch::kFloat64);
  const double constant = -0.5 * z.size(-1) * std::log(2.0 * M_PI);
  torch::Tensor quadratic = torch::mm(zd * zd, inv.t()) -
                            2.0 * torch::mm(zd, (md * inv).t()) +
                            (md * md * inv).sum(1).unsqueeze(0);
  torch::Tensor log_components =
      constant + 0.5 * inv.log().sum(1).unsqueeze(0) - 0.5 * quadratic;
  torch::Tensor log_p = torch::logsumexp(log_components, 1) -
                        std::log(static_cast<double>(prior_means.size(0)));
  return (log_q - log_p.to(z.scalar_type())).mean();
}

LossTerms MuglLoss(const torch::Tensor& rot6d, const torch::Tensor& root,
                   const torch::Tensor& seq, const torch::Tensor& kl,
                   const LossTargets& targets, const LossWeights& w,
                   double kl_weight, const LossDenominators* global) {
  const int64_t b = rot6d.size(0), t = rot6d.size(1);
  // Every mean as (this batch's sum) / (the whole batch's count): one
  // process's batch is the whole batch; a rank's shard gets the global
  // counts and returns its share.
  const LossDenominators g =
      global != nullptr ? *global : LocalLossDenominators(targets);
  LossTerms out;
  const torch::Tensor& mask = targets.mask;
  torch::Tensor positions =
      PositionsFromRot6d(rot6d, targets.mean_pose, w.reference_kinematics);
  torch::Tensor is_leg = torch::zeros({b}, torch::kFloat32);
  {
    auto labels = targets.labels.accessor<int64_t, 1>();
    auto flag = is_leg.accessor<float, 1>();
    for (int64_t i = 0; i < b; ++i) {
      for (int c : w.leg_classes) {
        if (labels[i] == c) flag[i] = 1.0f;
      }
    }
  }
  if (w.reference_kinematics) {
    // The published code's tensor operations.
    torch::Tensor error3d = positions - targets.positions;
    out.l3d = MaskedShare(error3d.slice(2, 0, 72), mask.slice(2, 0, 72),
                          g.mask_person1) +
              MaskedShare(error3d.slice(2, 72, 144), mask.slice(2, 72, 144),
                          g.mask_person2);
    // Each position-mask entry covers two 6-D numbers, in order.
    torch::Tensor mask6 =
        mask.unsqueeze(3).expand({b, t, 144, 2}).reshape({b, t, 288});
    torch::Tensor error6 = (rot6d - targets.rot6d).abs();
    out.l6d = (error6 * mask6).sum() /
              (2.0 * (g.mask_person1 + g.mask_person2) + kMaskEps);
    std::vector<int64_t> legs;
    for (int p = 0; p < 2; ++p) {
      for (int j : w.leg_joints) legs.push_back(p * kJoints + j);
    }
    torch::Tensor leg_index = torch::tensor(legs, torch::kInt64);
    torch::Tensor leg_error =
        (error6 * mask6).view({b, t, 48, 6}).index_select(2, leg_index);
    torch::Tensor leg_mask =
        mask6.view({b, t, 48, 6}).index_select(2, leg_index);
    torch::Tensor per_sample =
        leg_error.sum({1, 2, 3}) / (leg_mask.sum({1, 2, 3}) + kMaskEps);
    out.leg =
        (per_sample * is_leg.to(per_sample.scalar_type())).sum() / g.samples;
  } else {
    ScopedStageTimer timer("loss: pose terms");
    PoseLossNormalizers n;
    n.mask_p1 = g.mask_person1;
    n.mask_p2 = g.mask_person2;
    n.batch = g.samples;
    torch::Tensor terms =
        PoseLossTerms(rot6d, positions, targets.rot6d, targets.positions, mask,
                      is_leg, w.leg_joints, n);
    out.l3d = terms[0];
    out.l6d = terms[1];
    out.leg = terms[2];
  }
  out.root = MaskedShare(root - targets.root, mask.slice(2, 0, 6), g.mask_root);
  out.seq = (seq - targets.seq).abs().sum() / (g.samples * t * seq.size(2));
  // `kl` is the mean over this batch's b samples.
  out.kl = global != nullptr ? kl * (static_cast<double>(b) / g.samples) : kl;
  out.total = w.local * (out.l3d + w.rot6d * out.l6d + w.leg * out.leg) +
              kl_weight * out.kl + w.root * out.root + w.seq * out.seq;
  return out;
}

}  // namespace mugl
