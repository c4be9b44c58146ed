#include "train/train_progress.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace mugl {

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const int64_t s = static_cast<int64_t>(std::llround(seconds));
  if (s >= 3600) return absl::StrFormat("%dh%02dm", s / 3600, (s % 3600) / 60);
  if (s >= 60) return absl::StrFormat("%dm%02ds", s / 60, s % 60);
  return absl::StrFormat("%ds", s);
}

std::string FormatProgress(const StepReport& r, int width) {
  constexpr int kBar = 20;
  const double done = r.steps_per_epoch > 0
                          ? static_cast<double>(r.step) / r.steps_per_epoch
                          : 0.0;
  const int filled = std::clamp(static_cast<int>(done * kBar), 0, kBar);
  std::string bar(filled, '#');
  bar.append(kBar - filled, '.');
  std::string line = absl::StrFormat(
      "epoch %d/%d [%s] %d/%d loss %.4g 3d %.3g 6d %.3g leg %.3g kl %.4g "
      "root %.3g seq %.3g | %.0f samples/s ETA %s",
      r.epoch + 1, r.epochs, bar, r.step, r.steps_per_epoch, r.loss.total,
      r.loss.l3d, r.loss.l6d, r.loss.leg, r.loss.kl, r.loss.root, r.loss.seq,
      r.samples_per_second, FormatDuration(r.eta_seconds));
  if (r.world_size > 1) {
    line = absl::StrFormat("[%d ranks] ", r.world_size) + line;
  }
  if (width > 0 && static_cast<int>(line.size()) > width) line.resize(width);
  return line;
}

}  // namespace mugl
