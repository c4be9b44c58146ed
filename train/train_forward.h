// Training-speed forward passes of the MUGL network: the same parameters
// (MuglNet's modules, state-dict names unchanged), the same math as
// MuglNet::Encode / Decode, differentiable, written for speed. LibTorch's
// CPU convolutions (without MKL-DNN, as Debian builds it) run small images
// one at a time and build im2col copies; here no convolution is left:
//   1 x 1 blocks  encode_t*, decode_t* (BasicBlock(C, O, 1)): the frames
//             and samples are laid side by side, channel-major (C, N H W),
//             so each convolution is one matrix product (conv1 and
//             shortcut.conv, which read the same input, one product);
//   kernel-1 Conv1d  the root and length-curve encoders and the length
//             decoder: matrix products in the same layout;
//   kernel-5 Conv1d  the trajectory decoder: unfolded windows times the
//             weight matrix, channels-last;
//   conv1     BasicBlock(1, 1, 1) on every frame's 44 x 2 plane: each 1 x 1
//             one-channel convolution is x * w + b, element-wise;
//   encoder1  BasicBlock(1, 1, 5) on every frame's 48 x 6 image: its two
//             5 x 5 convolutions (conv1 and shortcut.conv) in one pass over
//             the frames (frame_conv5x5.h); its input is the data, which
//             needs no gradient; conv2 is element-wise.
// BatchNorm runs as torch's own batch_norm with the module's parameters and
// buffers (on the same channels, whatever the layout): in training mode it
// normalises with batch statistics and updates running_mean, running_var
// (unbiased) and num_batches_tracked exactly as BatchNorm2d does; in eval
// mode it uses the running statistics. Given a BatchNormSync (data-parallel
// training, sync_batch_norm.h), every BatchNorm in training mode uses the
// statistics of the global batch of all ranks instead; without one
// (nullptr), the results are unchanged bit for bit.
//
// Who may call it: the trainer, benchmarks and tests. Not synchronised (in
// training mode it updates the BatchNorm buffers). Throws c10::Error on bad
// shapes (wrap in RunTorchGuarded).
#ifndef MUGL_TRAIN_TRAIN_FORWARD_H_
#define MUGL_TRAIN_TRAIN_FORWARD_H_

#include <torch/torch.h>

#include "model/mugl_net.h"
#include "train/sync_batch_norm.h"

namespace mugl {

// As MuglNetImpl::Encode.
EncoderOutput FastEncode(MuglNetImpl& net, const torch::Tensor& x,
                         const torch::Tensor& y, const torch::Tensor& v,
                         const torch::Tensor& root, const torch::Tensor& seq,
                         BatchNormSync* sync = nullptr);

// As MuglNetImpl::Decode.
DecoderOutput FastDecode(MuglNetImpl& net, const torch::Tensor& z,
                         const torch::Tensor& y, const torch::Tensor& v,
                         BatchNormSync* sync = nullptr);

// A BasicBlock(C, O, 1) on a channel-major (C, M) activation: (O, M).
torch::Tensor PointwiseBlock(BasicBlockImpl& block, const torch::Tensor& x,
                             BatchNormSync* sync = nullptr);

// The one-channel blocks on their own: x (M, 1, 44, 2) for a 1 x 1 block,
// (M, 1, 48, 6) for a 5 x 5 one (whose input must not need a gradient).
torch::Tensor OneChannelBlock1x1(BasicBlockImpl& block, const torch::Tensor& x,
                                 BatchNormSync* sync = nullptr);
torch::Tensor OneChannelBlock5x5(BasicBlockImpl& block, const torch::Tensor& x,
                                 BatchNormSync* sync = nullptr);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_FORWARD_H_
