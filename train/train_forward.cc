#include "train/train_forward.h"

#include "train/frame_conv5x5.h"
#include "train/stage_timer.h"

namespace mugl {
namespace {

// BatchNorm2d's forward on the module's own parameters and buffers; x is
// (N, C, ...) with the channels on axis 1. With a `sync` in training mode,
// over the global batch of all ranks (sync_batch_norm.h).
torch::Tensor Norm(torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x,
                   BatchNormSync* sync) {
  const bool training = bn.is_training();
  if (training) {
    torch::NoGradGuard no_grad;
    bn.num_batches_tracked.add_(1);
  }
  if (training && sync != nullptr) return SyncBatchNorm2d(bn, x, *sync);
  return torch::batch_norm(
      x, bn.weight, bn.bias, bn.running_mean, bn.running_var, training,
      bn.options.momentum().value(), bn.options.eps(), /*cudnn_enabled=*/false);
}

// BatchNorm of a channel-major (C, M) activation: as (1, C, M), the same
// statistics per channel as BatchNorm2d over (N, C, H, W) with M = N H W.
torch::Tensor NormRows(torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x,
                       BatchNormSync* sync) {
  return Norm(bn, x.unsqueeze(0), sync).squeeze(0);
}

// A one-channel 1 x 1 convolution: x * w + b.
torch::Tensor Scale(torch::nn::Conv2dImpl& conv, const torch::Tensor& x) {
  return torch::addcmul(conv.bias.reshape({}), x, conv.weight.reshape({}));
}

// The weight of a 1 x 1 (or kernel-1) convolution as an (out, in) matrix.
torch::Tensor Matrix(const torch::Tensor& weight) {
  return weight.reshape({weight.size(0), weight.size(1)});
}

// A kernel-1 convolution of a channel-major (C, M) activation.
torch::Tensor Pointwise(const torch::Tensor& weight, const torch::Tensor& bias,
                        const torch::Tensor& x) {
  return torch::addmm(bias.unsqueeze(1), Matrix(weight), x);
}

torch::Tensor PointwiseConv1d(torch::nn::Conv1dImpl& conv,
                              const torch::Tensor& x) {
  return Pointwise(conv.weight, conv.bias, x);
}

// (N, C, L) -> channel-major (C, N L), and back.
torch::Tensor ToRows(const torch::Tensor& x) {
  return x.transpose(0, 1).reshape({x.size(1), x.size(0) * x.size(2)});
}
torch::Tensor FromRows(const torch::Tensor& x, int64_t n) {
  return x.view({x.size(0), n, x.size(1) / n}).transpose(0, 1);
}

// A kernel-5 Conv1d with swish on a channels-last (N, L, C) activation:
// (N, L - 4, out). The unfolded windows (N, L - 4, C, 5) match the
// weight's (out, C, 5) order.
torch::Tensor Conv1dK5Swish(torch::nn::Conv1dImpl& conv,
                            const torch::Tensor& x) {
  const int64_t n = x.size(0), l = x.size(1) - 4, c = x.size(2);
  torch::Tensor windows = x.unfold(1, 5, 1).reshape({n * l, c * 5});
  torch::Tensor y =
      torch::addmm(conv.bias, windows,
                   conv.weight.reshape({conv.weight.size(0), c * 5}).t());
  return torch::silu(y).view({n, l, conv.weight.size(0)});
}

}  // namespace

torch::Tensor PointwiseBlock(BasicBlockImpl& b, const torch::Tensor& x,
                             BatchNormSync* sync) {
  // conv1 and shortcut.conv read the same input; two products (one product
  // of the stacked weights measured slower: its backward splits the
  // gradient back with zero-filled copies).
  torch::Tensor y = torch::silu(
      NormRows(*b.bn1, Pointwise(b.conv1->weight, b.conv1->bias, x), sync));
  y = torch::silu(
      NormRows(*b.bn2, Pointwise(b.conv2->weight, b.conv2->bias, y), sync));
  y = y +
      NormRows(*b.shortcut->bn,
               Pointwise(b.shortcut->conv->weight, b.shortcut->conv->bias, x),
               sync);
  return torch::silu(y);
}

torch::Tensor OneChannelBlock1x1(BasicBlockImpl& b, const torch::Tensor& x,
                                 BatchNormSync* sync) {
  torch::Tensor y = torch::silu(Norm(*b.bn1, Scale(*b.conv1, x), sync));
  y = torch::silu(Norm(*b.bn2, Scale(*b.conv2, y), sync));
  y = y + Norm(*b.shortcut->bn, Scale(*b.shortcut->conv, x), sync);
  return torch::silu(y);
}

torch::Tensor OneChannelBlock5x5(BasicBlockImpl& b, const torch::Tensor& x,
                                 BatchNormSync* sync) {
  const int64_t m = x.size(0), h = x.size(2), w = x.size(3);
  // conv1 and shortcut.conv read the same images: one two-output pass.
  torch::Tensor both =
      FrameConv5x5(x.reshape({m, h, w}),
                   torch::cat({b.conv1->weight, b.shortcut->conv->weight}, 0),
                   torch::cat({b.conv1->bias, b.shortcut->conv->bias}, 0));
  // (2, M, oh, ow): each output is one channel, so BatchNorm may see it as
  // (1, 1, M oh ow).
  const int64_t oh = both.size(2), ow = both.size(3);
  torch::Tensor first = both.select(0, 0).reshape({1, 1, m * oh * ow});
  torch::Tensor skip = both.select(0, 1).reshape({1, 1, m * oh * ow});
  torch::Tensor y = torch::silu(Norm(*b.bn1, first, sync));
  y = torch::silu(Norm(*b.bn2, Scale(*b.conv2, y), sync));
  y = y + Norm(*b.shortcut->bn, skip, sync);
  return torch::silu(y).view({m, 1, oh, ow});
}

EncoderOutput FastEncode(MuglNetImpl& net, const torch::Tensor& x,
                         const torch::Tensor& y, const torch::Tensor& v,
                         const torch::Tensor& root, const torch::Tensor& seq,
                         BatchNormSync* sync) {
  const int64_t n = x.size(0);
  torch::Tensor f;
  {
    ScopedStageTimer timer("encoder1 block (5x5, per frame)");
    f = OneChannelBlock5x5(*net.encoder1,
                           x.reshape({n * NetDims::kFrames, 1, 48, 6}), sync);
  }
  torch::Tensor f_local;
  {
    ScopedStageTimer timer("encode_t blocks");
    // The 64 frames are the channels of a 44 x 2 plane: channel-major
    // (64, N 88) through the three 1 x 1 blocks, then (N, 4 88).
    torch::Tensor rows = ToRows(f.view({n, NetDims::kFrames, 88}));
    rows = PointwiseBlock(
        *net.encode_t2,
        PointwiseBlock(*net.encode_t1,
                       PointwiseBlock(*net.encode_t, rows, sync), sync),
        sync);
    f_local = FromRows(rows, n).reshape({n, NetDims::kLatent});
  }

  torch::Tensor g = ToRows(root);  // (64, N 6)
  g = torch::silu(PointwiseConv1d(*net.r_encoder0, g));
  g = torch::silu(PointwiseConv1d(*net.r_encoder1, g));
  g = torch::silu(PointwiseConv1d(*net.r_encoder2, g));
  g = torch::silu(PointwiseConv1d(*net.r_encoder3, g));
  torch::Tensor f_global = net.r_encoder4(FromRows(g, n).reshape({n, 24}));

  torch::Tensor q = ToRows(seq);  // (64, N)
  q = torch::relu(PointwiseConv1d(*net.seq_encoder0, q));
  q = torch::relu(PointwiseConv1d(*net.seq_encoder1, q));
  q = torch::relu(PointwiseConv1d(*net.seq_encoder2, q));
  q = torch::relu(PointwiseConv1d(*net.seq_encoder3, q));
  torch::Tensor f_seq = torch::relu(net.seq_encoder4(q.t()));

  torch::Tensor stats =
      net.hidden2latent(torch::cat({f_local, f_global, f_seq, y, v}, 1));
  EncoderOutput out;
  out.mean = stats.slice(1, 0, NetDims::kLatent);
  out.variance =
      torch::softplus(stats.slice(1, NetDims::kLatent, 2 * NetDims::kLatent)) +
      1e-8;
  return out;
}

DecoderOutput FastDecode(MuglNetImpl& net, const torch::Tensor& z,
                         const torch::Tensor& y, const torch::Tensor& v,
                         BatchNormSync* sync) {
  const int64_t n = z.size(0);
  DecoderOutput out;
  out.hidden = net.latent2hidden(torch::cat({z, y, v}, 1));

  // The length curve: channel-major (C, N) through the kernel-1 layers.
  torch::Tensor s = torch::relu(net.seq_decoder1(out.hidden)).t();  // (4, N)
  s = torch::relu(PointwiseConv1d(*net.seq_decoder2, s));
  s = torch::relu(PointwiseConv1d(*net.seq_decoder3, s));
  s = torch::relu(PointwiseConv1d(*net.seq_decoder4, s));
  s = PointwiseConv1d(*net.seq_decoder5, s).t().unsqueeze(2);  // (N, 64, 1)
  out.seq = torch::sigmoid(torch::cumsum(s, 1));

  torch::Tensor h4 = out.hidden.view({n, 4, 88});
  torch::Tensor local;
  {
    ScopedStageTimer timer("decode_t blocks");
    local = PointwiseBlock(
        *net.decode_t2,
        PointwiseBlock(*net.decode_t1,
                       PointwiseBlock(*net.decode_t, ToRows(h4), sync), sync),
        sync);  // (64, N 88)
  }
  {
    ScopedStageTimer timer("conv1 block (1x1, per frame)");
    // Element-wise with one-channel statistics: any layout will do.
    local =
        OneChannelBlock1x1(*net.conv1, local.unsqueeze(0).unsqueeze(0), sync)
            .squeeze(0)
            .squeeze(0);
  }
  {
    ScopedStageTimer timer("decoder linear");
    out.rot6d = net.decoder(FromRows(local, n));  // (N, 64, 88) -> 288
  }

  // The trajectory: channels-last (N, L, C) through the kernel-5 layers.
  torch::Tensor r = h4.transpose(1, 2);  // (N, 88, 4)
  r = Conv1dK5Swish(*net.root1, r);
  r = Conv1dK5Swish(*net.root2, r);
  r = Conv1dK5Swish(*net.root3, r);
  r = Conv1dK5Swish(*net.root4, r);         // (N, 72, 64)
  out.root = net.root5(r.transpose(1, 2));  // (N, 64, 6)
  return out;
}

}  // namespace mugl
