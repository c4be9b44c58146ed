// The fast inference path of MUGL's decoder: BatchNorm folded into the
// convolutions, 1x1 convolutions and the Linear layers as batch-invariant
// matrix products (fast_matmul.h) over channel-major batches, the one-channel
// residual block and all activations as tight element-wise loops. It computes
// what MuglNetImpl::Decode computes (tests compare the two on random inputs).
//
// Who may call it: the generator. A FastDecoder is immutable after Create and
// Decode is thread-safe given one Workspace per calling thread.
#ifndef MUGL_MODEL_FAST_DECODER_H_
#define MUGL_MODEL_FAST_DECODER_H_

#include <cstddef>
#include <functional>
#include <memory>
#include <new>
#include <vector>

#include "absl/status/statusor.h"

namespace mugl {

class MuglNetImpl;  // model/mugl_net.h

// Scratch memory for one thread's Decode calls: one buffer per intermediate
// of FastDecoder's micro-batch, named for what it holds. Each accessor takes
// the micro-batch's size (m motions, at most FastDecoder::kMicroBatch; or the
// packed frame count `rows`, at most 64 m), grows its buffer to the shape it
// documents and returns it; buffers never shrink, so once a workspace has seen
// the largest sizes, Decode allocates nothing. Shapes are row-major, P = 88
// (the hidden vector's 44 x 2 plane). The buffers are distinct: no two alias.
//
// Who may call it: FastDecoder fills it; its callers only create one and pass
// it to Decode. Thread-compatible, not synchronised: one workspace per thread.
class DecoderWorkspace {
 public:
  // n x 352 for the whole batch: latent2hidden's output, when the caller
  // does not ask for it.
  float* Hidden(int n);
  // n x 64: the length curve, when a frame limit needs it and the caller does
  // not ask for it.
  float* LengthCurve(int n);
  // n: the frame counts when the caller does not ask for them (all 64).
  int* Lengths(int n);
  // n: the motions in decoding order (by length).
  int* Order(int n);
  // 4 x m x P: the hidden vector as channel-major planes (x0), the input of
  // both the pose blocks and the trajectory.
  float* Plane(int m);
  // 8 x m x P, 32 x m x P, 64 x m x P: the outputs of the residual blocks
  // decode_t, decode_t1 and decode_t2 (whose 64 channels are the frames).
  float* Block1(int m);
  float* Block2(int m);
  float* Block3(int m);
  // (2 x 64) x m x P: a residual block's conv1 and shortcut outputs, room for
  // the largest block's; the three blocks take turns with it.
  float* BlockScratch(int m);
  // rows x P: the one-channel block's output, each motion's frames packed
  // after the previous motion's (the pose layer's input).
  float* PackedPoseInput(int rows);
  // rows x 288: the pose layer's product for the packed frames.
  float* PackedPose(int rows);
  // The trajectory convolutions' im2col, (in x 5) x (m x out length): room for
  // the largest, root4's (32 x 5) x (m x 72).
  float* Im2col(int m);
  // The trajectory convolutions' outputs, channel-major: root1's 8 x m x 84,
  // then root3's 32 x m x 76 (room for the latter).
  float* TrajectoryPing(int m);
  // root2's 16 x m x 80, then root4's 64 x m x 72 (room for the latter).
  float* TrajectoryPong(int m);
  // (64 x m) x 6: root5's product, rows (frame, motion).
  float* Root5(int m);

 private:
  // 64-byte-aligned storage (whole cache lines for the kernels' loads).
  template <typename T>
  struct AlignedAllocator {
    using value_type = T;
    AlignedAllocator() = default;
    template <typename U>
    explicit AlignedAllocator(const AlignedAllocator<U>&) {}
    T* allocate(size_t n) {
      return static_cast<T*>(
          ::operator new(n * sizeof(T), std::align_val_t(kAlignment)));
    }
    void deallocate(T* p, size_t) {
      ::operator delete(p, std::align_val_t(kAlignment));
    }
    bool operator==(const AlignedAllocator&) const { return true; }
    bool operator!=(const AlignedAllocator&) const { return false; }
  };
  static constexpr size_t kAlignment = 64;
  using Buffer = std::vector<float, AlignedAllocator<float>>;
  static float* Grow(Buffer& buffer, size_t size);

  Buffer hidden_;
  Buffer length_curve_;
  Buffer plane_;
  Buffer block1_;
  Buffer block2_;
  Buffer block3_;
  Buffer block_scratch_;
  Buffer packed_pose_input_;
  Buffer packed_pose_;
  Buffer im2col_;
  Buffer trajectory_ping_;
  Buffer trajectory_pong_;
  Buffer root5_;
  std::vector<int> lengths_;
  std::vector<int> order_;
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
  // motion, and its rows from L on are left as they were. The hidden layer
  // and the length curves run over all n motions at once; the rest in
  // micro-batches of motions of similar lengths (sorted by L), which cannot
  // change a motion's bytes (see kMicroBatch). `on_micro_batch`, when set,
  // is called after each micro-batch with its m motions' indices in [0, n):
  // their rot6d and root rows are written and still in cache, so the caller
  // can finish them (kinematics) before the next micro-batch evicts them.
  using MicroBatchDone = std::function<void(const int* motions, int m)>;
  void Decode(int n, const float* z, const int* class_ids, const float* views,
              float* hidden, float* seq, float* rot6d, float* root,
              DecoderWorkspace* workspace, const FrameLimit* limit = nullptr,
              const MicroBatchDone& on_micro_batch = nullptr) const;

  // Motions decoded per inner pass (bounds the workspace to a few MB). A
  // motion's bytes do not depend on the others of its micro-batch: every
  // product is MatMul (fast_matmul.h), whose elements each take the same
  // fixed-order chain whatever the product's shape, and every element-wise
  // kernel computes each element the same way wherever it sits in its row
  // (fast_math.h); the rows a micro-batch computes beyond a motion's own
  // frames are never read for it.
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
  // Decodes m <= kMicroBatch motions given their hidden vectors: the
  // channel-major plane, pose, trajectory. motions: the m motions' indices
  // into h (n x 352), all_lengths (their frame counts, in [1, 64]) and the
  // outputs rot6d (n x 64 x 288) and root (n x 64 x 6).
  void DecodeMicroBatch(int m, const float* h, const int* motions,
                        const int* all_lengths, float* rot6d, float* root,
                        DecoderWorkspace* ws) const;
  // h (m x 352) = latent2hidden(cat(z, onehot(class), view)).
  void ComputeHidden(int m, const float* z, const int* class_ids,
                     const float* views, float* h) const;
  // seq (m x 64) = the length curve of each hidden vector in h.
  void ComputeLengthCurve(int m, const float* h, float* seq) const;
  // The local pose from x0 (4 x m x 88): frames [0, lengths[i]) of
  // motion motions[i]'s rot6d (n x 64 x 288); max_length is the largest of
  // the lengths.
  void DecodePose(int m, const float* x0, const int* motions,
                  const int* lengths, int max_length, float* rot6d,
                  DecoderWorkspace* ws) const;
  // The trajectory from x0: frames [0, lengths[i]) of motion motions[i]'s
  // root (n x 64 x 6).
  void DecodeTrajectory(int m, const float* x0, const int* motions,
                        const int* lengths, int max_length, float* root,
                        DecoderWorkspace* ws) const;
  // x: in x cols (channel-major); result: the first out_rows of the block's
  // out x cols output (the block's output channels are independent given
  // conv1's, so a prefix costs only its share of conv2 and the shortcut).
  void RunBlock(const Block& block, const float* x, int cols, int out_rows,
                float* scratch, float* result) const;
  // The first out_rows output channels of a swish-activated Conv1d.
  void RunConv1dSwish(const Conv1d& conv, const float* x, int m, int length_in,
                      int out_rows, float* col, float* result) const;

  // latent2hidden split by input: z part, per-class column, view columns.
  std::vector<float> w_hidden_z_t_;    // 352 x 352 (in x out)
  std::vector<float> w_hidden_class_;  // 120 x 352 (class x out)
  std::vector<float> w_hidden_view_;   // 6 x 352
  std::vector<float> b_hidden_;        // 352
  // Length curve: Linear(352, 4) then 1x1 convs 4-8-16-32-64.
  std::vector<float> w_seq_[5];
  std::vector<float> b_seq_[5];
  Block decode_t_, decode_t1_, decode_t2_;
  float scalar_block_[6] = {};   // a1 c1 a2 c2 a3 c3 of `conv1`
  std::vector<float> w_pose_t_;  // 88 x 288 (in x out)
  std::vector<float> b_pose_;    // 288
  Conv1d root_[4];
  std::vector<float> w_root5_t_;  // 72 x 6 (in x out)
  std::vector<float> b_root5_;    // 6
};

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_DECODER_H_
