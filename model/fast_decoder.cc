#include "model/fast_decoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "model/fast_math.h"
#include "model/fast_matmul.h"
#include "model/mugl_net.h"
#include "model/torch_guard.h"

namespace mugl {
namespace {

constexpr int kLatent = NetDims::kLatent;  // 352
constexpr int kFrames = NetDims::kFrames;  // 64
constexpr int kPlane = 88;                 // 44 x 2
constexpr int kPose = NetDims::kPoseDim;   // 288
constexpr int kPlaneChannels = 4;          // kLatent = 4 planes of 88

// Output channels of the pose residual blocks decode_t, decode_t1, decode_t2
// (the last's are the frames).
constexpr int kBlock1Channels = 8;
constexpr int kBlock2Channels = 32;
constexpr int kBlock3Channels = kFrames;

// The trajectory's kernel-5 convolutions root1..root4: channels 4-8-16-32-64
// over lengths 88-84-80-76-72.
constexpr int kRootKernel = 5;
constexpr int kRootChannels[5] = {kPlaneChannels, 8, 16, 32, kFrames};
// The length of root<i+1>'s input, i in [0, 4); of root4's output for i = 4.
constexpr int RootLength(int i) { return kPlane - i * (kRootKernel - 1); }
// Floats per motion of root<i+1>'s im2col, (in x 5) x out length.
constexpr size_t RootIm2colPerMotion(int i) {
  return static_cast<size_t>(kRootChannels[i]) * kRootKernel *
         RootLength(i + 1);
}
// Floats per motion of root<i+1>'s output, out channels x out length.
constexpr size_t RootOutputPerMotion(int i) {
  return static_cast<size_t>(kRootChannels[i + 1]) * RootLength(i + 1);
}

std::vector<float> ToVector(const torch::Tensor& t) {
  torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(),
                            c.data_ptr<float>() + c.numel());
}

// Folds BatchNorm (eval mode) into the preceding convolution, computing in
// double: W' = s W, b' = s (b - mean) + beta, s = gamma / sqrt(var + eps).
void FoldConvBn(const torch::nn::Conv2d& conv, const torch::nn::BatchNorm2d& bn,
                float* w_out, float* b_out) {
  torch::Tensor w = conv->weight.detach().to(torch::kFloat64).contiguous();
  torch::Tensor b = conv->bias.detach().to(torch::kFloat64);
  torch::Tensor scale =
      bn->weight.detach().to(torch::kFloat64) /
      torch::sqrt(bn->running_var.to(torch::kFloat64) + bn->options.eps());
  torch::Tensor shift = bn->bias.detach().to(torch::kFloat64) -
                        scale * bn->running_mean.to(torch::kFloat64);
  const int64_t out = w.size(0);
  torch::Tensor folded_w = (w.view({out, -1}) * scale.view({out, 1}))
                               .to(torch::kFloat32)
                               .contiguous();
  torch::Tensor folded_b = (scale * b + shift).to(torch::kFloat32).contiguous();
  std::memcpy(w_out, folded_w.data_ptr<float>(),
              folded_w.numel() * sizeof(float));
  std::memcpy(b_out, folded_b.data_ptr<float>(), out * sizeof(float));
}

// Row-major C (m x n) = A (m x k) . B (k x n), each element by the same
// fixed-order chain whatever m and n (fast_matmul.h).
inline void Gemm(int m, int n, int k, const float* a, const float* b,
                 float* c) {
  MatMul(m, n, k, a, k, b, n, c, n);
}

inline float Relu(float x) { return x > 0.0f ? x : 0.0f; }

}  // namespace

float* DecoderWorkspace::Grow(Buffer& buffer, size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

float* DecoderWorkspace::Hidden(int n) {
  return Grow(hidden_, static_cast<size_t>(n) * kLatent);
}

float* DecoderWorkspace::LengthCurve(int n) {
  return Grow(length_curve_, static_cast<size_t>(n) * kFrames);
}

int* DecoderWorkspace::Lengths(int n) {
  if (lengths_.size() < static_cast<size_t>(n)) lengths_.resize(n);
  return lengths_.data();
}

int* DecoderWorkspace::Order(int n) {
  if (order_.size() < static_cast<size_t>(n)) order_.resize(n);
  return order_.data();
}

float* DecoderWorkspace::Plane(int m) {
  return Grow(plane_, static_cast<size_t>(kPlaneChannels) * m * kPlane);
}

float* DecoderWorkspace::Block1(int m) {
  return Grow(block1_, static_cast<size_t>(kBlock1Channels) * m * kPlane);
}

float* DecoderWorkspace::Block2(int m) {
  return Grow(block2_, static_cast<size_t>(kBlock2Channels) * m * kPlane);
}

float* DecoderWorkspace::Block3(int m) {
  return Grow(block3_, static_cast<size_t>(kBlock3Channels) * m * kPlane);
}

float* DecoderWorkspace::BlockScratch(int m) {
  return Grow(block_scratch_,
              static_cast<size_t>(2 * kBlock3Channels) * m * kPlane);
}

float* DecoderWorkspace::PackedPoseInput(int rows) {
  return Grow(packed_pose_input_, static_cast<size_t>(rows) * kPlane);
}

float* DecoderWorkspace::PackedPose(int rows) {
  return Grow(packed_pose_, static_cast<size_t>(rows) * kPose);
}

float* DecoderWorkspace::Im2col(int m) {
  constexpr size_t kLargest =
      std::max({RootIm2colPerMotion(0), RootIm2colPerMotion(1),
                RootIm2colPerMotion(2), RootIm2colPerMotion(3)});
  static_assert(kLargest == RootIm2colPerMotion(3), "root4's is the largest");
  return Grow(im2col_, kLargest * m);
}

float* DecoderWorkspace::TrajectoryPing(int m) {
  constexpr size_t kLargest =
      std::max(RootOutputPerMotion(0), RootOutputPerMotion(2));
  static_assert(kLargest == RootOutputPerMotion(2), "root3's is the larger");
  return Grow(trajectory_ping_, kLargest * m);
}

float* DecoderWorkspace::TrajectoryPong(int m) {
  constexpr size_t kLargest =
      std::max(RootOutputPerMotion(1), RootOutputPerMotion(3));
  static_assert(kLargest == RootOutputPerMotion(3), "root4's is the larger");
  return Grow(trajectory_pong_, kLargest * m);
}

float* DecoderWorkspace::Root5(int m) {
  return Grow(root5_, static_cast<size_t>(kFrames) * m * NetDims::kRootDim);
}

absl::StatusOr<std::unique_ptr<FastDecoder>> FastDecoder::Create(
    MuglNetImpl& net) {
  return RunTorchGuarded(
      "building the fast decoder",
      [&]() -> absl::StatusOr<std::unique_ptr<FastDecoder>> {
        torch::NoGradGuard no_grad;
        std::unique_ptr<FastDecoder> d(new FastDecoder());

        torch::Tensor w = net.latent2hidden->weight.detach().contiguous();
        d->w_hidden_z_t_ = ToVector(w.slice(1, 0, kLatent).t());
        d->w_hidden_class_ =
            ToVector(w.slice(1, kLatent, kLatent + NetDims::kClasses).t());
        d->w_hidden_view_ =
            ToVector(w.slice(1, kLatent + NetDims::kClasses).t());
        d->b_hidden_ = ToVector(net.latent2hidden->bias);

        d->w_seq_[0] = ToVector(net.seq_decoder1->weight);
        d->b_seq_[0] = ToVector(net.seq_decoder1->bias);
        torch::nn::Conv1d seq_convs[4] = {net.seq_decoder2, net.seq_decoder3,
                                          net.seq_decoder4, net.seq_decoder5};
        for (int i = 0; i < 4; ++i) {
          d->w_seq_[i + 1] = ToVector(seq_convs[i]->weight);
          d->b_seq_[i + 1] = ToVector(seq_convs[i]->bias);
        }

        auto fold_block = [](BasicBlockImpl& b, Block* block) {
          block->out = b.conv1->weight.size(0);
          block->in = b.conv1->weight.size(1);
          const int in = block->in, out = block->out;
          block->w_first.resize(2 * out * in);
          block->b_first.resize(2 * out);
          block->w_second.resize(out * out);
          block->b_second.resize(out);
          FoldConvBn(b.conv1, b.bn1, block->w_first.data(),
                     block->b_first.data());
          FoldConvBn(b.shortcut->conv, b.shortcut->bn,
                     block->w_first.data() + out * in,
                     block->b_first.data() + out);
          FoldConvBn(b.conv2, b.bn2, block->w_second.data(),
                     block->b_second.data());
        };
        fold_block(*net.decode_t, &d->decode_t_);
        fold_block(*net.decode_t1, &d->decode_t1_);
        fold_block(*net.decode_t2, &d->decode_t2_);

        float* s = d->scalar_block_;
        FoldConvBn(net.conv1->conv1, net.conv1->bn1, &s[0], &s[1]);
        FoldConvBn(net.conv1->conv2, net.conv1->bn2, &s[2], &s[3]);
        FoldConvBn(net.conv1->shortcut->conv, net.conv1->shortcut->bn, &s[4],
                   &s[5]);

        d->w_pose_t_ = ToVector(net.decoder->weight.t());
        d->b_pose_ = ToVector(net.decoder->bias);

        torch::nn::Conv1d roots[4] = {net.root1, net.root2, net.root3,
                                      net.root4};
        for (int i = 0; i < 4; ++i) {
          Conv1d& c = d->root_[i];
          c.out = roots[i]->weight.size(0);
          c.in = roots[i]->weight.size(1);
          c.kernel = roots[i]->weight.size(2);
          c.w = ToVector(roots[i]->weight);
          c.b = ToVector(roots[i]->bias);
        }
        d->w_root5_t_ = ToVector(net.root5->weight.t());
        d->b_root5_ = ToVector(net.root5->bias);
        return d;
      });
}

void FastDecoder::Decode(int n, const float* z, const int* class_ids,
                         const float* views, float* hidden, float* seq,
                         float* rot6d, float* root, DecoderWorkspace* workspace,
                         const FrameLimit* limit,
                         const MicroBatchDone& on_micro_batch) const {
  if (n <= 0) return;
  // The per-motion layers for the whole batch at once: hidden vectors, the
  // length curves and the frame counts.
  float* h = hidden ? hidden : workspace->Hidden(n);
  ComputeHidden(n, z, class_ids, views, h);
  // The length curve is needed for the lengths even when not asked for.
  if (!seq && limit) seq = workspace->LengthCurve(n);
  if (seq) ComputeLengthCurve(n, h, seq);
  int* lengths = limit ? limit->lengths : workspace->Lengths(n);
  int* order = workspace->Order(n);
  for (int i = 0; i < n; ++i) {
    lengths[i] = limit ? LengthFromCurve(seq + static_cast<size_t>(i) * kFrames,
                                         kFrames, limit->length_threshold)
                       : kFrames;
    order[i] = i;
  }
  // Micro-batches of motions of similar lengths, so that the layers whose
  // channels are time steps stop near each motion's own length.
  std::stable_sort(order, order + n,
                   [&](int a, int b) { return lengths[a] < lengths[b]; });
  for (int start = 0; start < n; start += kMicroBatch) {
    const int m = std::min(kMicroBatch, n - start);
    DecodeMicroBatch(m, h, order + start, lengths, rot6d, root, workspace);
    if (on_micro_batch) on_micro_batch(order + start, m);
  }
}

void FastDecoder::RunBlock(const Block& block, const float* x, int cols,
                           int out_rows, float* scratch, float* result) const {
  const int in = block.in, out = block.out;
  // scratch = [conv1; first out_rows of shortcut] . x, a prefix of w_first's
  // rows: (out + out_rows) x cols.
  Gemm(out + out_rows, cols, in, block.w_first.data(), x, scratch);
  for (int o = 0; o < out; ++o) {
    BiasSwish(scratch + static_cast<size_t>(o) * cols, cols, block.b_first[o]);
  }
  Gemm(out_rows, cols, out, block.w_second.data(), scratch, result);
  for (int o = 0; o < out_rows; ++o) {
    ResidualSwish(result + static_cast<size_t>(o) * cols,
                  scratch + static_cast<size_t>(out + o) * cols, cols,
                  block.b_second[o], block.b_first[out + o]);
  }
}

void FastDecoder::RunConv1dSwish(const Conv1d& conv, const float* x, int m,
                                 int length_in, int out_rows, float* col,
                                 float* result) const {
  const int length_out = length_in - conv.kernel + 1;
  const int cols = m * length_out;
  // im2col: col[(c k)][(n l)] = x[c][n][l + k].
  for (int c = 0; c < conv.in; ++c) {
    for (int k = 0; k < conv.kernel; ++k) {
      float* row = col + static_cast<size_t>(c * conv.kernel + k) * cols;
      for (int i = 0; i < m; ++i) {
        std::memcpy(row + i * length_out,
                    x + (static_cast<size_t>(c) * m + i) * length_in + k,
                    length_out * sizeof(float));
      }
    }
  }
  Gemm(out_rows, cols, conv.in * conv.kernel, conv.w.data(), col, result);
  for (int o = 0; o < out_rows; ++o) {
    BiasSwish(result + static_cast<size_t>(o) * cols, cols, conv.b[o]);
  }
}

void FastDecoder::DecodeMicroBatch(int m, const float* h, const int* motions,
                                   const int* all_lengths, float* rot6d,
                                   float* root, DecoderWorkspace* ws) const {
  int lengths[kMicroBatch];
  int max_length = 0;
  for (int i = 0; i < m; ++i) {
    lengths[i] = all_lengths[motions[i]];
    max_length = std::max(max_length, lengths[i]);
  }
  // Channel-major input plane x0[c][i][p] = h[motions[i]][c * 88 + p].
  float* x0 = ws->Plane(m);
  for (int c = 0; c < kPlaneChannels; ++c) {
    for (int i = 0; i < m; ++i) {
      std::memcpy(x0 + (static_cast<size_t>(c) * m + i) * kPlane,
                  h + static_cast<size_t>(motions[i]) * kLatent + c * kPlane,
                  kPlane * sizeof(float));
    }
  }
  DecodePose(m, x0, motions, lengths, max_length, rot6d, ws);
  DecodeTrajectory(m, x0, motions, lengths, max_length, root, ws);
}

void FastDecoder::ComputeHidden(int m, const float* z, const int* class_ids,
                                const float* views, float* h) const {
  // hidden = latent2hidden(cat(z, onehot(y), v)).
  Gemm(m, kLatent, kLatent, z, w_hidden_z_t_.data(), h);
  for (int i = 0; i < m; ++i) {
    float* hi = h + static_cast<size_t>(i) * kLatent;
    const float* wc =
        w_hidden_class_.data() + static_cast<size_t>(class_ids[i]) * kLatent;
    const float* v = views + i * NetDims::kViewDim;
    for (int o = 0; o < kLatent; ++o) hi[o] += b_hidden_[o] + wc[o];
    for (int k = 0; k < NetDims::kViewDim; ++k) {
      const float* wv = w_hidden_view_.data() + k * kLatent;
      const float vk = v[k];
      for (int o = 0; o < kLatent; ++o) hi[o] += vk * wv[o];
    }
  }
}

void FastDecoder::ComputeLengthCurve(int m, const float* h, float* seq) const {
  for (int i = 0; i < m; ++i) {
    const float* hi = h + static_cast<size_t>(i) * kLatent;
    float a[64], b[64];
    for (int o = 0; o < 4; ++o) {
      float acc = b_seq_[0][o];
      const float* w = w_seq_[0].data() + o * kLatent;
      for (int k = 0; k < kLatent; ++k) acc += w[k] * hi[k];
      a[o] = Relu(acc);
    }
    int width = 4;
    for (int layer = 1; layer < 5; ++layer) {
      const int out = static_cast<int>(b_seq_[layer].size());
      for (int o = 0; o < out; ++o) {
        float acc = b_seq_[layer][o];
        const float* w = w_seq_[layer].data() + o * width;
        for (int k = 0; k < width; ++k) acc += w[k] * a[k];
        b[o] = layer < 4 ? Relu(acc) : acc;
      }
      std::memcpy(a, b, out * sizeof(float));
      width = out;
    }
    float* si = seq + static_cast<size_t>(i) * kFrames;
    float running = 0;
    for (int t = 0; t < kFrames; ++t) {
      running += a[t];
      si[t] = running;
    }
    SigmoidArray(si, si, kFrames);
  }
}

void FastDecoder::DecodePose(int m, const float* x0, const int* motions,
                             const int* lengths, int max_length, float* rot6d,
                             DecoderWorkspace* ws) const {
  const int cols = m * kPlane;
  // Three residual blocks over the (44 x 2) plane, the 64 output channels
  // being the time steps.
  float* scratch = ws->BlockScratch(m);
  float* x1 = ws->Block1(m);
  float* x2 = ws->Block2(m);
  float* x3 = ws->Block3(m);
  RunBlock(decode_t_, x0, cols, decode_t_.out, scratch, x1);
  RunBlock(decode_t1_, x1, cols, decode_t1_.out, scratch, x2);
  // decode_t2's 64 output channels are the time steps: only the first
  // max_length are needed.
  RunBlock(decode_t2_, x2, cols, max_length, scratch, x3);

  // The one-channel block on each motion's first L time steps, written
  // motion-major a[i][t][p], motions packed one after the other, so the pose
  // layer is one matrix product.
  int packed_rows = 0;
  int first_row[kMicroBatch];
  for (int i = 0; i < m; ++i) {
    first_row[i] = packed_rows;
    packed_rows += lengths[i];
  }
  float* a = ws->PackedPoseInput(packed_rows);
  const float* s = scalar_block_;
  for (int i = 0; i < m; ++i) {
    for (int t = 0; t < lengths[i]; ++t) {
      ScalarResidualBlock(x3 + (static_cast<size_t>(t) * m + i) * kPlane,
                          a + (static_cast<size_t>(first_row[i]) + t) * kPlane,
                          kPlane, s[0], s[1], s[2], s[3], s[4], s[5]);
    }
  }
  float* pose = ws->PackedPose(packed_rows);
  Gemm(packed_rows, kPose, kPlane, a, w_pose_t_.data(), pose);
  for (int i = 0; i < m; ++i) {
    for (int t = 0; t < lengths[i]; ++t) {
      const float* src = pose + (static_cast<size_t>(first_row[i]) + t) * kPose;
      float* dst =
          rot6d + (static_cast<size_t>(motions[i]) * kFrames + t) * kPose;
      for (int o = 0; o < kPose; ++o) dst[o] = src[o] + b_pose_[o];
    }
  }
}

void FastDecoder::DecodeTrajectory(int m, const float* x0, const int* motions,
                                   const int* lengths, int max_length,
                                   float* root, DecoderWorkspace* ws) const {
  // Four kernel-5 convolutions over the 88-long rows of x0.
  float* col = ws->Im2col(m);
  float* ping = ws->TrajectoryPing(m);
  float* pong = ws->TrajectoryPong(m);
  const float* input = x0;
  int length = kPlane;
  for (int layer = 0; layer < 4; ++layer) {
    float* output = (layer % 2 == 0) ? ping : pong;
    // root4's 64 output channels are the time steps.
    const int out_rows = layer == 3 ? max_length : root_[layer].out;
    RunConv1dSwish(root_[layer], input, m, length, out_rows, col, output);
    length -= root_[layer].kernel - 1;
    input = output;
  }
  // input: [t < max_length][m][72]; root5 over the last axis, rows (t, i).
  float* r5 = ws->Root5(m);
  Gemm(max_length * m, NetDims::kRootDim, length, input, w_root5_t_.data(), r5);
  for (int i = 0; i < m; ++i) {
    for (int t = 0; t < lengths[i]; ++t) {
      const float* src =
          r5 + (static_cast<size_t>(t) * m + i) * NetDims::kRootDim;
      float* dst = root + (static_cast<size_t>(motions[i]) * kFrames + t) *
                              NetDims::kRootDim;
      for (int k = 0; k < NetDims::kRootDim; ++k) dst[k] = src[k] + b_root5_[k];
    }
  }
}

}  // namespace mugl
