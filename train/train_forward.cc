#include "train/train_forward.h"

namespace mugl {
namespace {

// BatchNorm2d's forward on the module's own parameters and buffers.
torch::Tensor Norm(torch::nn::BatchNorm2dImpl& bn, const torch::Tensor& x) {
  const bool training = bn.is_training();
  if (training) {
    torch::NoGradGuard no_grad;
    bn.num_batches_tracked.add_(1);
  }
  return torch::batch_norm(
      x, bn.weight, bn.bias, bn.running_mean, bn.running_var, training,
      bn.options.momentum().value(), bn.options.eps(), /*cudnn_enabled=*/false);
}

// A one-channel 1 x 1 convolution: x * w + b.
torch::Tensor Scale(torch::nn::Conv2dImpl& conv, const torch::Tensor& x) {
  return torch::addcmul(conv.bias.reshape({}), x, conv.weight.reshape({}));
}

}  // namespace

torch::Tensor OneChannelBlock1x1(BasicBlockImpl& b, const torch::Tensor& x) {
  torch::Tensor y = torch::silu(Norm(*b.bn1, Scale(*b.conv1, x)));
  y = torch::silu(Norm(*b.bn2, Scale(*b.conv2, y)));
  y = y + Norm(*b.shortcut->bn, Scale(*b.shortcut->conv, x));
  return torch::silu(y);
}

torch::Tensor OneChannelBlock5x5(BasicBlockImpl& b, const torch::Tensor& x) {
  const int64_t m = x.size(0), h = x.size(2), w = x.size(3);
  const int64_t k = b.conv1->weight.size(2);
  const int64_t oh = h - k + 1, ow = w - k + 1;
  // conv1 and shortcut.conv read the same images: one two-output
  // convolution. The M images are stacked into one tall image, so it is a
  // single large convolution; output rows that straddle two images are
  // dropped.
  torch::Tensor weight =
      torch::cat({b.conv1->weight, b.shortcut->conv->weight}, 0);
  torch::Tensor bias = torch::cat({b.conv1->bias, b.shortcut->conv->bias}, 0);
  torch::Tensor tall = torch::conv2d(x.reshape({1, 1, m * h, w}), weight,
                                     bias);  // (1, 2, M*H - k + 1, ow)
  tall = torch::constant_pad_nd(tall, {0, 0, 0, k - 1});
  torch::Tensor both = tall.view({2, m, h, ow}).slice(2, 0, oh);
  torch::Tensor first = both.select(0, 0).unsqueeze(1);  // (M, 1, oh, ow)
  torch::Tensor skip = both.select(0, 1).unsqueeze(1);
  torch::Tensor y = torch::silu(Norm(*b.bn1, first));
  y = torch::silu(Norm(*b.bn2, Scale(*b.conv2, y)));
  y = y + Norm(*b.shortcut->bn, skip);
  return torch::silu(y);
}

EncoderOutput FastEncode(MuglNetImpl& net, const torch::Tensor& x,
                         const torch::Tensor& y, const torch::Tensor& v,
                         const torch::Tensor& root, const torch::Tensor& seq) {
  const int64_t n = x.size(0);
  torch::Tensor f = OneChannelBlock5x5(
      *net.encoder1, x.reshape({n * NetDims::kFrames, 1, 48, 6}));
  f = f.reshape({n, NetDims::kFrames, 44, 2});
  f = net.encode_t2(net.encode_t1(net.encode_t(f)));
  torch::Tensor f_local = f.reshape({n, NetDims::kLatent});

  torch::Tensor g = torch::silu(net.r_encoder0(root));
  g = torch::silu(net.r_encoder1(g));
  g = torch::silu(net.r_encoder2(g));
  g = torch::silu(net.r_encoder3(g));
  torch::Tensor f_global = net.r_encoder4(g.reshape({n, 24}));

  torch::Tensor q = torch::relu(net.seq_encoder0(seq));
  q = torch::relu(net.seq_encoder1(q));
  q = torch::relu(net.seq_encoder2(q));
  q = torch::relu(net.seq_encoder3(q));
  torch::Tensor f_seq = torch::relu(net.seq_encoder4(q.reshape({n, 4})));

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
                         const torch::Tensor& y, const torch::Tensor& v) {
  const int64_t n = z.size(0);
  DecoderOutput out;
  out.hidden = net.latent2hidden(torch::cat({z, y, v}, 1));

  torch::Tensor s = torch::relu(net.seq_decoder1(out.hidden)).view({n, 4, 1});
  s = torch::relu(net.seq_decoder2(s));
  s = torch::relu(net.seq_decoder3(s));
  s = torch::relu(net.seq_decoder4(s));
  s = net.seq_decoder5(s);
  out.seq = torch::sigmoid(torch::cumsum(s, 1));

  torch::Tensor h4 = out.hidden.view({n, 4, 88});
  torch::Tensor local = h4.view({n, 4, 44, 2});
  local = net.decode_t2(net.decode_t1(net.decode_t(local)));
  local = OneChannelBlock1x1(*net.conv1,
                             local.reshape({n * NetDims::kFrames, 1, 44, 2}));
  out.rot6d = net.decoder(local.reshape({n, NetDims::kFrames, 88}));

  torch::Tensor r = torch::silu(net.root1(h4));
  r = torch::silu(net.root2(r));
  r = torch::silu(net.root3(r));
  r = torch::silu(net.root4(r));
  out.root = net.root5(r);
  return out;
}

}  // namespace mugl
