// Training-speed forward passes of the MUGL network: the same parameters
// (MuglNet's modules, state-dict names unchanged), the same math as
// MuglNet::Encode / Decode, differentiable, but with the one-channel
// per-frame residual blocks rewritten for speed:
//   conv1     BasicBlock(1, 1, 1) on every frame's 44 x 2 plane: each 1 x 1
//             one-channel convolution is x * w + b, element-wise;
//   encoder1  BasicBlock(1, 1, 5) on every frame's 48 x 6 image: its two
//             5 x 5 convolutions (conv1 and shortcut.conv) are one
//             two-output convolution over all frames stacked into one tall
//             image (rows straddling two frames are dropped); its input is
//             the data, which needs no gradient; conv2 is element-wise.
// BatchNorm runs as torch's own batch_norm with the module's parameters and
// buffers: in training mode it normalises with batch statistics and updates
// running_mean, running_var (unbiased) and num_batches_tracked exactly as
// BatchNorm2d does; in eval mode it uses the running statistics.
//
// Who may call it: the trainer, benchmarks and tests. Not synchronised (in
// training mode it updates the BatchNorm buffers). Throws c10::Error on bad
// shapes (wrap in RunTorchGuarded).
#ifndef MUGL_TRAIN_TRAIN_FORWARD_H_
#define MUGL_TRAIN_TRAIN_FORWARD_H_

#include <torch/torch.h>

#include "model/mugl_net.h"

namespace mugl {

// As MuglNetImpl::Encode.
EncoderOutput FastEncode(MuglNetImpl& net, const torch::Tensor& x,
                         const torch::Tensor& y, const torch::Tensor& v,
                         const torch::Tensor& root, const torch::Tensor& seq);

// As MuglNetImpl::Decode.
DecoderOutput FastDecode(MuglNetImpl& net, const torch::Tensor& z,
                         const torch::Tensor& y, const torch::Tensor& v);

// The one-channel blocks on their own: x (M, 1, 44, 2) for a 1 x 1 block,
// (M, 1, 48, 6) for a 5 x 5 one (whose input must not need a gradient).
torch::Tensor OneChannelBlock1x1(BasicBlockImpl& block, const torch::Tensor& x);
torch::Tensor OneChannelBlock5x5(BasicBlockImpl& block, const torch::Tensor& x);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_FORWARD_H_
