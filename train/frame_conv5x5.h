// The encoder's first convolutions for training: two one-channel 5 x 5
// "valid" convolutions (encoder1's conv1 and shortcut.conv, which read the
// same image) over every frame's 48 x 6 image at once, as one LibTorch
// autograd node with hand-written loops. The input is the data, so the
// backward pass gives only the weights' and biases' gradients. LibTorch's
// own convolution builds a 25-fold im2col copy of the frames for the
// forward pass and again for the weight gradient; this reads each image
// once.
//
// Who may call it: the training forward (train_forward.h), benchmarks and
// tests. Thread-safe; uses LibTorch's intra-op threads over frames. Throws
// c10::Error on bad shapes.
#ifndef MUGL_TRAIN_FRAME_CONV5X5_H_
#define MUGL_TRAIN_FRAME_CONV5X5_H_

#include <torch/torch.h>

namespace mugl {

// images (M, H, W), 5 <= H, W <= 64, float or double, no gradient; weight (O,
// 1, 5, 5) and bias (O), differentiable, O <= 4. Returns (O, M, H - 4, W - 4):
// out[o, m] = bias[o] + the valid cross-correlation of image m with
// weight[o] (as torch::conv2d computes it).
torch::Tensor FrameConv5x5(const torch::Tensor& images,
                           const torch::Tensor& weight,
                           const torch::Tensor& bias);

}  // namespace mugl

#endif  // MUGL_TRAIN_FRAME_CONV5X5_H_
