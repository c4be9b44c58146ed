// The charts mugl-eval draws: the loss curve of a training run (from its
// train.jsonl) and MMD per class for one or more evaluated checkpoints.
// Pure functions over plain data; thread-safe.
#ifndef MUGL_TRAIN_EVAL_PLOTS_H_
#define MUGL_TRAIN_EVAL_PLOTS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "train/eval.h"

namespace mugl {

// Reads a JSON-lines training log (one object per epoch) and draws total
// loss and each term per epoch on a log axis. InvalidArgument naming the
// line if one is not JSON.
absl::StatusOr<std::string> LossCurveSvg(const std::string& log_path);

// Bars of MMD-A (or MMD-S with `sequence`) per class, one series per
// report, named by `names`.
std::string MmdPerClassSvg(const std::vector<EvalReport>& reports,
                           const std::vector<std::string>& names,
                           bool sequence);

}  // namespace mugl

#endif  // MUGL_TRAIN_EVAL_PLOTS_H_
