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

// One training run's log for LossCurvesSvg.
struct LossRun {
  std::string path;  // its train.jsonl
  std::string name;  // legend name; empty: the path
};

struct LossChartOptions {
  // The terms to draw ("loss", "l3d", "l6d", "leg", "kl", "root", "seq");
  // empty: "loss" only.
  std::vector<std::string> terms;
  // x axis: epochs (epoch + 1, as LossCurveSvg) or training minutes (the
  // cumulative sum of each line's "seconds", the epoch's wall time; a line
  // without it adds nothing).
  bool minutes = false;
};

// Several runs on one log axis: one colour per run, one dash pattern per
// term, a legend entry "NAME" (one term) or "NAME: TERM" for each curve.
// InvalidArgument for an unknown term or a line that is not JSON; NotFound
// for a log that cannot be opened.
absl::StatusOr<std::string> LossCurvesSvg(const std::vector<LossRun>& runs,
                                          const LossChartOptions& options);

// Bars of MMD-A (or MMD-S with `sequence`) per class, one series per
// report, named by `names`.
std::string MmdPerClassSvg(const std::vector<EvalReport>& reports,
                           const std::vector<std::string>& names,
                           bool sequence);

}  // namespace mugl

#endif  // MUGL_TRAIN_EVAL_PLOTS_H_
