// Adam with L2 weight decay, as torch.optim.Adam (amsgrad off) computes it,
// with its state in plain named tensors so a run can be saved and resumed
// exactly. For the trainer and tests; not synchronised (one trainer owns
// one). Throws c10::Error on LibTorch failures: callers wrap it in
// RunTorchGuarded.
#ifndef MUGL_TRAIN_TRAIN_ADAM_H_
#define MUGL_TRAIN_TRAIN_ADAM_H_

#include <torch/torch.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "model/state_dict.h"

namespace mugl {

struct AdamConfig {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.001;
};

class AdamOptimizer {
 public:
  // `params`: the trained parameters by name (they must outlive this).
  AdamOptimizer(std::vector<std::pair<std::string, torch::Tensor>> params,
                AdamConfig config);

  // One update with learning rate `lr` from the parameters' .grad(); a
  // parameter without a gradient is skipped (as torch does).
  void Step(double lr);
  void ZeroGrad();

  int64_t steps() const { return steps_; }
  // "adam.<name>.exp_avg", "adam.<name>.exp_avg_sq", "adam.step".
  StateDict ExportState() const;
  // Restores what ExportState gave; InvalidArgument on a missing or
  // mis-shaped entry.
  absl::Status ImportState(const StateDict& state);

 private:
  std::vector<std::pair<std::string, torch::Tensor>> params_;
  std::vector<torch::Tensor> exp_avg_, exp_avg_sq_;
  AdamConfig config_;
  int64_t steps_ = 0;
};

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_ADAM_H_
