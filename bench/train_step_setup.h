// The synthetic training step of train_bench and train_profile: a MuglNet in
// training mode, one batch of random targets of the training file's shapes,
// Adam, and the step the trainer runs (forward, KL, loss; the caller runs
// backward and the optimiser). Header-only; for benchmarks.
#ifndef MUGL_BENCH_TRAIN_STEP_SETUP_H_
#define MUGL_BENCH_TRAIN_STEP_SETUP_H_

#include <torch/torch.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/mugl_net.h"
#include "train/loss.h"
#include "train/stage_timer.h"
#include "train/train_adam.h"
#include "train/train_forward.h"

extern "C" void openblas_set_num_threads(int num_threads);

namespace mugl {

struct TrainStepSetup {
  int batch;
  MuglNet net;
  LossTargets t;
  torch::Tensor y, v;
  std::unique_ptr<AdamOptimizer> adam;

  TrainStepSetup(int batch_size, int threads) : batch(batch_size) {
    at::set_num_threads(threads);
    openblas_set_num_threads(threads);
    torch::manual_seed(1);
    net->train();
    t.rot6d = torch::randn({batch, 64, 288});
    t.mask = torch::ones({batch, 64, 144});
    t.labels = torch::randint(0, 120, {batch}, torch::kInt64);
    t.root = torch::randn({batch, 64, 6}) * 0.1;
    t.seq = torch::rand({batch, 64, 1});
    t.mean_pose = torch::randn({batch, 144}) * 0.1;
    t.positions = PositionsFromRot6d(t.rot6d, t.mean_pose);
    y = torch::one_hot(t.labels, 120).to(torch::kFloat32);
    v = t.rot6d.select(1, 0).slice(1, 0, 6).contiguous();
    std::vector<std::pair<std::string, torch::Tensor>> params;
    for (auto& p : net->named_parameters()) {
      if (p.value().requires_grad()) params.emplace_back(p.key(), p.value());
    }
    adam = std::make_unique<AdamOptimizer>(params, AdamConfig{});
  }

  // The loss of one step; `fast` = the training forward (train_forward.h),
  // else the modules with the published code's kinematics and KL. Stages
  // are timed into `times` when given.
  torch::Tensor ForwardLoss(StageTimes* times = nullptr, bool fast = true) {
    StageTimesScope scope(times);
    EncoderOutput e;
    {
      ScopedStageTimer timer("encoder");
      e = fast ? FastEncode(*net, t.rot6d, y, v, t.root, t.seq)
               : net->Encode(t.rot6d, y, v, t.root, t.seq);
    }
    torch::Tensor z = e.mean + e.variance.sqrt() * torch::randn_like(e.mean);
    torch::Tensor kl;
    {
      ScopedStageTimer timer("mixture KL");
      kl = fast ? MixtureKl(z, e.mean, e.variance, net->PriorMeans(),
                            net->PriorVariances())
                : MixtureKlDirect(z, e.mean, e.variance, net->PriorMeans(),
                                  net->PriorVariances());
    }
    DecoderOutput d;
    {
      ScopedStageTimer timer("decoder");
      d = fast ? FastDecode(*net, z, y, v) : net->Decode(z, y, v);
    }
    LossWeights weights;
    weights.reference_kinematics = !fast;  // the published code's FK
    ScopedStageTimer timer("loss");
    return MuglLoss(d.rot6d, d.root, d.seq, kl, t, weights, 0.1).total;
  }

  void Step(bool fast) {
    torch::Tensor total = ForwardLoss(nullptr, fast);
    adam->ZeroGrad();
    total.backward();
    adam->Step(1e-4);
  }
};

}  // namespace mugl

#endif  // MUGL_BENCH_TRAIN_STEP_SETUP_H_
