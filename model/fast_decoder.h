// The fast inference path of MUGL's decoder: BatchNorm folded into the
// convolutions, 1x1 convolutions and the Linear layers as single-threaded
// BLAS matrix products over channel-major batches, the one-channel residual
// block and all activations as tight element-wise loops. It computes what
// MuglNetImpl::Decode computes (tests compare the two on random inputs).
//
// Who may call it: the generator. A FastDecoder is immutable after Create and
// Decode is thread-safe given one Workspace per calling thread.
#ifndef MUGL_MODEL_FAST_DECODER_H_
#define MUGL_MODEL_FAST_DECODER_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "model/mugl_net.h"

namespace mugl {

// Scratch memory for one thread's Decode calls. Not synchronised.
class DecoderWorkspace {
 public:
  float* Get(int slot, size_t size);

 private:
  std::vector<std::vector<float>> buffers_;
};

class FastDecoder {
 public:
  // Folds the network's (eval-mode) parameters. Fails only if LibTorch does.
  static absl::StatusOr<std::unique_ptr<FastDecoder>> Create(MuglNetImpl& net);

  // Asks Decode for each motion's first L frames only, L being the length
  // its curve gives (LengthFromCurve with `length_threshold`): the frames a
  // motion keeps. Most motions keep a quarter of the 64 (the published
  // weights: 11 to 25 frames), so the pose layer, the last residual block's
  // time channels and the trajectory's last convolution shrink with L.
  struct FrameLimit {
    float length_threshold = 0;
    int* lengths = nullptr;  // n; receives each motion's L
  };

  // Decodes n motions. z: n x 352; class_ids: n; views: n x 6. Outputs (any
  // may be null except rot6d and root): hidden n x 352, seq n x 64 (the
  // length curve), rot6d n x 64 x 288, root n x 64 x 6. Without `limit`, all
  // 64 frames of rot6d and root are written; with it, frames [0, L) of each
  // motion, and its rows from L on are left as they were.
  void Decode(int n, const float* z, const int* class_ids, const float* views,
              float* hidden, float* seq, float* rot6d, float* root,
              DecoderWorkspace* workspace,
              const FrameLimit* limit = nullptr) const;

  // Motions decoded per inner pass (bounds the workspace to a few MB).
  static constexpr int kMicroBatch = 8;

 private:
  // A residual block with BatchNorm folded: [conv1; shortcut] stacked as one
  // (2 out) x in matrix, conv2 as out x out.
  struct Block {
    int in = 0, out = 0;
    std::vector<float> w_first;   // (2 out) x in: conv1 rows, then shortcut
    std::vector<float> b_first;   // 2 out
    std::vector<float> w_second;  // out x out
    std::vector<float> b_second;  // out
  };
  struct Conv1d {
    int in = 0, out = 0, kernel = 0;
    std::vector<float> w;  // out x (in * kernel)
    std::vector<float> b;  // out
  };

  FastDecoder() = default;
  // lengths: m frames to write per motion, each in [1, 64].
  void DecodeMicroBatch(int m, const float* z, const int* class_ids,
                        const float* views, float* hidden, float* seq,
                        float* rot6d, float* root, DecoderWorkspace* ws,
                        const float* length_threshold, int* lengths) const;
  // x: in x cols (channel-major); result: the first out_rows of the block's
  // out x cols output (the block's output channels are independent given
  // conv1's, so a prefix costs only its share of conv2 and the shortcut).
  void RunBlock(const Block& block, const float* x, int cols, int out_rows,
                float* scratch, float* result) const;
  // The first out_rows output channels of a swish-activated Conv1d.
  void RunConv1dSwish(const Conv1d& conv, const float* x, int m, int length_in,
                      int out_rows, float* col, float* result) const;

  // latent2hidden split by input: z part (352 x 352, row-major, transposed
  // use), per-class column, view columns.
  std::vector<float> w_hidden_z_;      // 352 x 352 (out x in)
  std::vector<float> w_hidden_class_;  // 120 x 352 (class x out)
  std::vector<float> w_hidden_view_;   // 6 x 352
  std::vector<float> b_hidden_;        // 352
  // Length curve: Linear(352, 4) then 1x1 convs 4-8-16-32-64.
  std::vector<float> w_seq_[5];
  std::vector<float> b_seq_[5];
  Block decode_t_, decode_t1_, decode_t2_;
  float scalar_block_[6] = {};  // a1 c1 a2 c2 a3 c3 of `conv1`
  std::vector<float> w_pose_;   // 288 x 88
  std::vector<float> b_pose_;   // 288
  Conv1d root_[4];
  std::vector<float> w_root5_;  // 6 x 72
  std::vector<float> b_root5_;  // 6
};

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_DECODER_H_
