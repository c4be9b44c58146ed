// The published training loss of MUGL (ARCHITECTURE.md, "Training recipe"),
// on LibTorch tensors, differentiable in the predictions:
//
//   total = w_local * (L_3d + w_6d * L_6d + w_leg * L_leg)
//           + kl_weight * KL + w_root * L_root + w_seq * L_seq
//
// All reconstruction terms are L1 means over valid entries, sum(|e| * m) /
// (sum(m) + 1e-7), as the published trainer computes them:
//   L_3d    forward-kinematics positions of each person (with each sample's
//           mean_pose), person 1 and person 2 each a masked mean, summed;
//   L_6d    6-D rotations, each mask entry covering two of them;
//   L_leg   6-D error on the leg joints of both people, a masked mean per
//           sample, times 1 for leg classes and 0 otherwise, averaged over
//           the batch;
//   L_root  person 1's root and person 2's displacement, under person 1's
//           first six mask entries;
//   L_seq   the length curve, unmasked mean;
//   KL      mean over the batch of log N(z; mu, var) - log((1/K) sum_k
//           N(z; mean_k, var_k)), by a stable log-sum-exp.
//
// Who may call it: the trainer, benchmarks and tests. Pure functions;
// thread-safe. They throw c10::Error on bad shapes (wrap in RunTorchGuarded).
#ifndef MUGL_TRAIN_LOSS_H_
#define MUGL_TRAIN_LOSS_H_

#include <torch/torch.h>

#include <vector>

namespace mugl {

struct LossWeights {
  double local = 10.0;  // lambda3 of the published trainer
  double rot6d = 10.0;  // lambda1
  double leg = 30.0;    // lambda4
  double root = 1.0;
  double seq = 2.0;  // lambda5
  std::vector<int> leg_classes = {56, 57, 58, 59, 98, 99, 101};
  std::vector<int> leg_joints = {1, 2, 4, 5, 7, 8, 10, 11};  // of each person
  // Compute L_3d with ForwardKinematicsTorch (per-joint matrix products, as
  // the published batch_rigid_transform) and the pose terms with the
  // published tensor operations, instead of the fused kinematics
  // (train_kinematics.h) and pose terms (pose_loss.h): the same values,
  // slower; for tests and benchmarks that mirror the published code.
  bool reference_kinematics = false;
};

// One batch of training targets (B samples).
struct LossTargets {
  torch::Tensor rot6d;      // (B, 64, 288)
  torch::Tensor mask;       // (B, 64, 144)
  torch::Tensor labels;     // (B) int64
  torch::Tensor root;       // (B, 64, 6): person 1's root, person 2 - 1
  torch::Tensor seq;        // (B, 64, 1)
  torch::Tensor mean_pose;  // (B, 144)
  torch::Tensor positions;  // (B, 64, 144): FK of rot6d with mean_pose
};

struct LossTerms {
  torch::Tensor total, l3d, l6d, leg, kl, root, seq;  // scalars
};

// Forward kinematics of both people: rot6d (B, T, 288), mean_pose (B, 144)
// -> (B, T, 144) local joint positions (person 1's 72, then person 2's).
torch::Tensor PositionsFromRot6d(const torch::Tensor& rot6d,
                                 const torch::Tensor& mean_pose,
                                 bool reference_kinematics = false);

// log N(z; mean, var) summed over the last dimension.
torch::Tensor LogNormal(const torch::Tensor& z, const torch::Tensor& mean,
                        const torch::Tensor& var);

// The KL term: z, mean, var (B, Z); prior_means, prior_vars (K, Z).
// Computed by matrix products in double; MixtureKlDirect evaluates every
// (sample, component) density separately, as the published code does.
torch::Tensor MixtureKlDirect(const torch::Tensor& z, const torch::Tensor& mean,
                              const torch::Tensor& var,
                              const torch::Tensor& prior_means,
                              const torch::Tensor& prior_vars);
torch::Tensor MixtureKl(const torch::Tensor& z, const torch::Tensor& mean,
                        const torch::Tensor& var,
                        const torch::Tensor& prior_means,
                        const torch::Tensor& prior_vars);

// Data-parallel training: the denominators of the loss's means over the
// GLOBAL batch (every rank's LocalLossDenominators summed), data only, no
// gradient. Given them, MuglLoss on one rank's shard returns that rank's
// share: its numerators over the global denominators, so that the sum of
// the ranks' terms (and of their gradients) is the loss of the whole batch.
struct LossDenominators {
  double mask_person1 = 0;  // sum of mask[..., 0:72]
  double mask_person2 = 0;  // sum of mask[..., 72:144]
  double mask_root = 0;     // sum of mask[..., 0:6]
  double samples = 0;       // B
};
LossDenominators LocalLossDenominators(const LossTargets& targets);

// The loss of predictions rot6d (B, 64, 288), root (B, 64, 6), seq
// (B, 64, 1) and a KL value against `targets`. `global` null: this batch is
// the whole batch (the single-process loss, unchanged). Else `kl` is the
// mean over this shard's B samples (as MixtureKl gives it) and is weighted
// by B / global->samples; the other terms as LossDenominators says.
LossTerms MuglLoss(const torch::Tensor& rot6d, const torch::Tensor& root,
                   const torch::Tensor& seq, const torch::Tensor& kl,
                   const LossTargets& targets, const LossWeights& weights,
                   double kl_weight, const LossDenominators* global = nullptr);

}  // namespace mugl

#endif  // MUGL_TRAIN_LOSS_H_
