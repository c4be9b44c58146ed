// The MUGL network as LibTorch modules, named exactly as in the published
// state dict (see ../shared/mugl-official/ARCHITECTURE.md), so the published
// weights load by name. This is the plain, module-by-module reference path:
// training uses it, and the fast inference path (fast_decoder.h) is checked
// against it.
//
// Who may call it: the generator, the importer, training and tests. A MuglNet
// is not synchronised; in eval mode (no grad) concurrent forward calls are
// safe because they only read the parameters.
#ifndef MUGL_MODEL_MUGL_NET_H_
#define MUGL_MODEL_MUGL_NET_H_

#include <torch/nn.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "model/state_dict.h"

namespace mugl {

// The published network's fixed sizes. The layer shapes are tied to them
// (352 = 4 x 88 = 4 x 44 x 2, 288 = 48 x 6 = 2 people x 24 joints x 6).
struct NetDims {
  static constexpr int kClasses = 120;
  static constexpr int kPeople = 2;
  static constexpr int kJoints = 24;
  static constexpr int kFrames = 64;
  static constexpr int kLatent = 352;
  static constexpr int kComponents = 120;
  static constexpr int kViewDim = 6;
  static constexpr int kPoseDim = kPeople * kJoints * 6;  // 288
  static constexpr int kRootDim = kPeople * 3;            // 6
};

torch::Tensor Swish(const torch::Tensor& x);

// conv + BatchNorm pair used as a residual block's shortcut.
class ShortcutImpl : public torch::nn::Module {
 public:
  ShortcutImpl(int in, int out, int kernel);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
};
TORCH_MODULE(Shortcut);

// BasicBlock(in, out, k) of ARCHITECTURE.md.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int in, int out, int kernel);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  Shortcut shortcut{nullptr};
};
TORCH_MODULE(BasicBlock);

// Outputs of the generation (decoder) path for a batch of N.
struct DecoderOutput {
  torch::Tensor hidden;  // (N, 352)
  torch::Tensor seq;     // (N, 64, 1) length curve
  torch::Tensor rot6d;   // (N, 64, 288)
  torch::Tensor root;    // (N, 64, 6)
};

// Outputs of the encoder path (training).
struct EncoderOutput {
  torch::Tensor mean;      // (N, 352)
  torch::Tensor variance;  // (N, 352), softplus + 1e-8
};

class MuglNetImpl : public torch::nn::Module {
 public:
  MuglNetImpl();

  // z (N, 352), y one-hot (N, 120), v (N, 6).
  DecoderOutput Decode(const torch::Tensor& z, const torch::Tensor& y,
                       const torch::Tensor& v);
  // x rot6d (N, 64, 288), y (N, 120), v (N, 6), root (N, 64, 6),
  // seq (N, 64, 1).
  EncoderOutput Encode(const torch::Tensor& x, const torch::Tensor& y,
                       const torch::Tensor& v, const torch::Tensor& root,
                       const torch::Tensor& seq);

  // Mixture prior from z_pre: means (K, 352) and variances (K, 352).
  torch::Tensor PriorMeans();
  torch::Tensor PriorVariances();

  // Copies `weights` into the parameters and buffers by name. Every name of
  // the network must be present with the right shape; unknown names are an
  // error. Returns InvalidArgument naming the first problem.
  absl::Status LoadStateDict(const StateDict& weights);
  // Parameters and buffers by name, in registration order (cloned).
  StateDict ExportStateDict() const;

  torch::Tensor z_pre, pi;
  BasicBlock encoder1{nullptr}, encode_t{nullptr}, encode_t1{nullptr},
      encode_t2{nullptr};
  BasicBlock conv1{nullptr}, decode_t{nullptr}, decode_t1{nullptr},
      decode_t2{nullptr};
  torch::nn::Linear decoder{nullptr}, mean{nullptr}, logvar{nullptr},
      hidden2latent{nullptr}, latent2hidden{nullptr};
  torch::nn::Conv1d root1{nullptr}, root2{nullptr}, root3{nullptr},
      root4{nullptr};
  torch::nn::Linear root5{nullptr};
  torch::nn::Conv1d r_encoder0{nullptr}, r_encoder1{nullptr},
      r_encoder2{nullptr}, r_encoder3{nullptr};
  torch::nn::Linear r_encoder4{nullptr};
  torch::nn::Conv1d seq_encoder0{nullptr}, seq_encoder1{nullptr},
      seq_encoder2{nullptr}, seq_encoder3{nullptr};
  torch::nn::Linear seq_encoder4{nullptr};
  torch::nn::Linear seq_decoder1{nullptr};
  torch::nn::Conv1d seq_decoder2{nullptr}, seq_decoder3{nullptr},
      seq_decoder4{nullptr}, seq_decoder5{nullptr};
};
TORCH_MODULE(MuglNet);

// Number of valid steps of a length curve: #{t : seq[t] <= threshold}, at
// least 1. `seq` has `frames` values.
int LengthFromCurve(const float* seq, int frames, float threshold);

}  // namespace mugl

#endif  // MUGL_MODEL_MUGL_NET_H_
