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

  // Decodes n motions. z: n x 352; class_ids: n; views: n x 6. Outputs (any
  // may be null except rot6d and root): hidden n x 352, seq n x 64 (the
  // length curve), rot6d n x 64 x 288, root n x 64 x 6.
  void Decode(int n, const float* z, const int* class_ids, const float* views,
              float* hidden, float* seq, float* rot6d, float* root,
              DecoderWorkspace* workspace) const;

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
  void DecodeMicroBatch(int m, const float* z, const int* class_ids,
                        const float* views, float* hidden, float* seq,
                        float* rot6d, float* root, DecoderWorkspace* ws) const;
  // x: in x cols (channel-major); result out x cols in `result`.
  void RunBlock(const Block& block, const float* x, int cols, float* scratch,
                float* result) const;
  void RunConv1dSwish(const Conv1d& conv, const float* x, int m, int length_in,
                      float* col, float* result) const;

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
