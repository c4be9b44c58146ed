#include "model/mugl_net.h"

#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "model/torch_guard.h"

namespace mugl {
namespace {

namespace nn = torch::nn;

nn::Conv2d MakeConv2d(int in, int out, int kernel) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel));
}

nn::Conv1d MakeConv1d(int in, int out, int kernel) {
  return nn::Conv1d(nn::Conv1dOptions(in, out, kernel));
}

std::string ShapeString(at::IntArrayRef sizes) {
  return absl::StrCat("(", absl::StrJoin(sizes, ", "), ")");
}

}  // namespace

torch::Tensor Swish(const torch::Tensor& x) { return x * torch::sigmoid(x); }

ShortcutImpl::ShortcutImpl(int in, int out, int kernel) {
  conv = register_module("conv", MakeConv2d(in, out, kernel));
  bn = register_module("bn", nn::BatchNorm2d(out));
}

torch::Tensor ShortcutImpl::forward(const torch::Tensor& x) {
  return bn(conv(x));
}

BasicBlockImpl::BasicBlockImpl(int in, int out, int kernel) {
  conv1 = register_module("conv1", MakeConv2d(in, out, kernel));
  bn1 = register_module("bn1", nn::BatchNorm2d(out));
  conv2 = register_module("conv2", MakeConv2d(out, out, 1));
  bn2 = register_module("bn2", nn::BatchNorm2d(out));
  shortcut = register_module("shortcut", Shortcut(in, out, kernel));
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = Swish(bn1(conv1(x)));
  y = Swish(bn2(conv2(y)));
  y = y + shortcut(x);
  return Swish(y);
}

MuglNetImpl::MuglNetImpl() {
  constexpr int kLatent = NetDims::kLatent;
  z_pre = register_parameter(
      "z_pre", torch::randn({1, 2 * NetDims::kComponents, kLatent}));
  pi = register_parameter(
      "pi", torch::full({NetDims::kComponents}, 1.0f / NetDims::kComponents),
      /*requires_grad=*/false);

  encoder1 = register_module("encoder1", BasicBlock(1, 1, 5));
  encode_t = register_module("encode_t", BasicBlock(64, 32, 1));
  encode_t1 = register_module("encode_t1", BasicBlock(32, 8, 1));
  encode_t2 = register_module("encode_t2", BasicBlock(8, 4, 1));
  conv1 = register_module("conv1", BasicBlock(1, 1, 1));
  decode_t = register_module("decode_t", BasicBlock(4, 8, 1));
  decode_t1 = register_module("decode_t1", BasicBlock(8, 32, 1));
  decode_t2 = register_module("decode_t2", BasicBlock(32, 64, 1));
  decoder = register_module("decoder", nn::Linear(88, NetDims::kPoseDim));
  mean = register_module("mean", nn::Linear(kLatent, kLatent));
  logvar = register_module("logvar", nn::Linear(kLatent, kLatent));
  hidden2latent = register_module(
      "hidden2latent",
      nn::Linear(kLatent + 20 + 4 + NetDims::kClasses + NetDims::kViewDim,
                 2 * kLatent));
  latent2hidden = register_module(
      "latent2hidden",
      nn::Linear(kLatent + NetDims::kClasses + NetDims::kViewDim, kLatent));
  root1 = register_module("root1", MakeConv1d(4, 8, 5));
  root2 = register_module("root2", MakeConv1d(8, 16, 5));
  root3 = register_module("root3", MakeConv1d(16, 32, 5));
  root4 = register_module("root4", MakeConv1d(32, 64, 5));
  root5 = register_module("root5", nn::Linear(72, NetDims::kRootDim));
  r_encoder0 = register_module("r_encoder0", MakeConv1d(64, 32, 1));
  r_encoder1 = register_module("r_encoder1", MakeConv1d(32, 16, 1));
  r_encoder2 = register_module("r_encoder2", MakeConv1d(16, 8, 1));
  r_encoder3 = register_module("r_encoder3", MakeConv1d(8, 4, 1));
  r_encoder4 = register_module("r_encoder4", nn::Linear(24, 20));
  seq_encoder0 = register_module("seq_encoder0", MakeConv1d(64, 32, 1));
  seq_encoder1 = register_module("seq_encoder1", MakeConv1d(32, 16, 1));
  seq_encoder2 = register_module("seq_encoder2", MakeConv1d(16, 8, 1));
  seq_encoder3 = register_module("seq_encoder3", MakeConv1d(8, 4, 1));
  seq_encoder4 = register_module("seq_encoder4", nn::Linear(4, 4));
  seq_decoder1 = register_module("seq_decoder1", nn::Linear(kLatent, 4));
  seq_decoder2 = register_module("seq_decoder2", MakeConv1d(4, 8, 1));
  seq_decoder3 = register_module("seq_decoder3", MakeConv1d(8, 16, 1));
  seq_decoder4 = register_module("seq_decoder4", MakeConv1d(16, 32, 1));
  seq_decoder5 = register_module("seq_decoder5", MakeConv1d(32, 64, 1));
}

DecoderOutput MuglNetImpl::Decode(const torch::Tensor& z,
                                  const torch::Tensor& y,
                                  const torch::Tensor& v) {
  const int64_t n = z.size(0);
  DecoderOutput out;
  out.hidden = latent2hidden(torch::cat({z, y, v}, 1));

  torch::Tensor s = torch::relu(seq_decoder1(out.hidden)).view({n, 4, 1});
  s = torch::relu(seq_decoder2(s));
  s = torch::relu(seq_decoder3(s));
  s = torch::relu(seq_decoder4(s));
  s = seq_decoder5(s);  // (N, 64, 1)
  out.seq = torch::sigmoid(torch::cumsum(s, 1));

  torch::Tensor h4 = out.hidden.view({n, 4, 88});

  torch::Tensor local = h4.view({n, 4, 44, 2});
  local = decode_t2(decode_t1(decode_t(local)));  // (N, 64, 44, 2)
  local = conv1(local.reshape({n * NetDims::kFrames, 1, 44, 2}));
  out.rot6d = decoder(local.reshape({n, NetDims::kFrames, 88}));

  torch::Tensor r = Swish(root1(h4));
  r = Swish(root2(r));
  r = Swish(root3(r));
  r = Swish(root4(r));  // (N, 64, 72)
  out.root = root5(r);
  return out;
}

EncoderOutput MuglNetImpl::Encode(const torch::Tensor& x,
                                  const torch::Tensor& y,
                                  const torch::Tensor& v,
                                  const torch::Tensor& root,
                                  const torch::Tensor& seq) {
  const int64_t n = x.size(0);
  torch::Tensor f = encoder1(x.reshape({n * NetDims::kFrames, 1, 48, 6}));
  f = f.reshape({n, NetDims::kFrames, 44, 2});
  f = encode_t2(encode_t1(encode_t(f)));
  torch::Tensor f_local = f.reshape({n, NetDims::kLatent});

  torch::Tensor g = Swish(r_encoder0(root));
  g = Swish(r_encoder1(g));
  g = Swish(r_encoder2(g));
  g = Swish(r_encoder3(g));
  torch::Tensor f_global = r_encoder4(g.reshape({n, 24}));

  torch::Tensor q = torch::relu(seq_encoder0(seq));
  q = torch::relu(seq_encoder1(q));
  q = torch::relu(seq_encoder2(q));
  q = torch::relu(seq_encoder3(q));
  torch::Tensor f_seq = torch::relu(seq_encoder4(q.reshape({n, 4})));

  torch::Tensor stats =
      hidden2latent(torch::cat({f_local, f_global, f_seq, y, v}, 1));
  EncoderOutput out;
  out.mean = stats.slice(1, 0, NetDims::kLatent);
  out.variance =
      torch::softplus(stats.slice(1, NetDims::kLatent, 2 * NetDims::kLatent)) +
      1e-8;
  return out;
}

torch::Tensor MuglNetImpl::PriorMeans() {
  return z_pre[0].slice(0, 0, NetDims::kComponents);
}

torch::Tensor MuglNetImpl::PriorVariances() {
  return torch::softplus(z_pre[0].slice(0, NetDims::kComponents,
                                        2 * NetDims::kComponents)) +
         1e-8;
}

absl::Status MuglNetImpl::LoadStateDict(const StateDict& weights) {
  return RunTorchGuarded(
      "loading the network's weights", [&]() -> absl::Status {
        std::map<std::string, torch::Tensor> own;
        for (auto& item : named_parameters(/*recurse=*/true)) {
          own[item.key()] = item.value();
        }
        for (auto& item : named_buffers(/*recurse=*/true)) {
          own[item.key()] = item.value();
        }
        std::map<std::string, const torch::Tensor*> given;
        for (const auto& [name, tensor] : weights) {
          if (own.find(name) == own.end()) {
            return absl::InvalidArgumentError(
                absl::StrCat("weights have an entry '", name,
                             "' that the MUGL network does not have"));
          }
          if (!given.emplace(name, &tensor).second) {
            return absl::InvalidArgumentError(
                absl::StrCat("weights name '", name, "' twice"));
          }
        }
        for (auto& [name, target] : own) {
          auto it = given.find(name);
          if (it == given.end()) {
            return absl::InvalidArgumentError(
                absl::StrCat("weights lack '", name, "'"));
          }
          const torch::Tensor& source = *it->second;
          if (source.sizes() != target.sizes()) {
            return absl::InvalidArgumentError(absl::StrCat(
                "weight '", name, "' has shape ", ShapeString(source.sizes()),
                ", the network needs ", ShapeString(target.sizes())));
          }
          if (source.is_floating_point() != target.is_floating_point()) {
            return absl::InvalidArgumentError(
                absl::StrCat("weight '", name, "' has the wrong element type"));
          }
          if (source.is_floating_point() &&
              !torch::isfinite(source).all().item<bool>()) {
            return absl::InvalidArgumentError(
                absl::StrCat("weight '", name, "' has non-finite values"));
          }
          torch::NoGradGuard no_grad;
          target.copy_(source.to(target.dtype()));
        }
        return absl::OkStatus();
      });
}

StateDict MuglNetImpl::ExportStateDict() const {
  StateDict out;
  for (const auto& item : named_parameters(/*recurse=*/true)) {
    out.emplace_back(item.key(), item.value().detach().clone());
  }
  for (const auto& item : named_buffers(/*recurse=*/true)) {
    out.emplace_back(item.key(), item.value().detach().clone());
  }
  return out;
}

int LengthFromCurve(const float* seq, int frames, float threshold) {
  int count = 0;
  for (int t = 0; t < frames; ++t) {
    if (seq[t] <= threshold) ++count;
  }
  return count < 1 ? 1 : count;
}

}  // namespace mugl
