#include "train/batch_norm_statistics.h"

#include <memory>
#include <vector>

namespace mugl {
namespace {

// Puts the layers' momenta back when it goes out of scope.
class MomentumRestorer {
 public:
  explicit MomentumRestorer(std::vector<torch::nn::BatchNorm2dImpl*> layers)
      : layers_(std::move(layers)) {
    for (torch::nn::BatchNorm2dImpl* bn : layers_) {
      saved_.push_back(bn->options.momentum());
    }
  }
  ~MomentumRestorer() {
    for (size_t i = 0; i < layers_.size(); ++i) {
      layers_[i]->options.momentum(saved_[i]);
    }
  }
  MomentumRestorer(const MomentumRestorer&) = delete;
  MomentumRestorer& operator=(const MomentumRestorer&) = delete;

  void Set(double momentum) {
    for (torch::nn::BatchNorm2dImpl* bn : layers_) {
      bn->options.momentum(momentum);
    }
  }

 private:
  std::vector<torch::nn::BatchNorm2dImpl*> layers_;
  std::vector<c10::optional<double>> saved_;  // torch's option type
};

}  // namespace

int EstimateBatchNormStatistics(torch::nn::Module& module, int batches,
                                const std::function<void(int)>& forward_batch) {
  std::vector<torch::nn::BatchNorm2dImpl*> layers;
  for (const std::shared_ptr<torch::nn::Module>& m :
       module.modules(/*include_self=*/true)) {
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm2dImpl*>(m.get())) {
      layers.push_back(bn);
    }
  }
  if (batches < 1) return static_cast<int>(layers.size());
  {
    torch::NoGradGuard no_grad;
    for (torch::nn::BatchNorm2dImpl* bn : layers) bn->reset_running_stats();
  }
  MomentumRestorer momenta(layers);
  for (int k = 0; k < batches; ++k) {
    momenta.Set(1.0 / (k + 1));
    forward_batch(k);
  }
  return static_cast<int>(layers.size());
}

}  // namespace mugl
