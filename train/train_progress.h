// The one-line progress bar of mugl-train: epoch, step, loss terms,
// samples/s and ETA (data-parallel: prefixed with "[W ranks]"), fitted to
// a terminal width. Pure; thread-safe.
#ifndef MUGL_TRAIN_TRAIN_PROGRESS_H_
#define MUGL_TRAIN_TRAIN_PROGRESS_H_

#include <string>

#include "train/trainer.h"

namespace mugl {

// E.g. "epoch 3/200 [#####.....] 45/120 loss 12.3 3d 0.21 6d 0.08 leg 0.01
// kl 35.2 root 0.12 seq 0.03 | 812 samples/s ETA 1h02m", cut to `width`.
std::string FormatProgress(const StepReport& report, int width);

// 3725 -> "1h02m", 75 -> "1m15s", 9 -> "9s".
std::string FormatDuration(double seconds);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_PROGRESS_H_
