#include "client/cli/progress_bar.h"

#include <algorithm>
#include <string>
#include <utility>

#include "absl/strings/str_format.h"
#include "absl/time/clock.h"

namespace mugl::client {
namespace {

constexpr int kCells = 20;
// Calls shorter than this never show a bar.
constexpr absl::Duration kShowAfter = absl::Milliseconds(300);
constexpr absl::Duration kRedrawEvery = absl::Milliseconds(100);

}  // namespace

ProgressBar::ProgressBar(std::FILE* out, bool enabled, int total,
                         std::string unit)
    : out_(out),
      enabled_(enabled && out != nullptr && total > 0),
      total_(total),
      unit_(std::move(unit)),
      start_(absl::Now()) {}

ProgressBar::~ProgressBar() { Finish(); }

std::string ProgressBar::Render(int done, int total, absl::Duration elapsed,
                                const std::string& unit) {
  const int clamped = std::clamp(done, 0, std::max(total, 0));
  const int filled = total > 0 ? clamped * kCells / total : 0;
  std::string bar(filled, '#');
  bar.append(kCells - filled, '.');
  const int width = static_cast<int>(std::to_string(total).size());
  return absl::StrFormat("[%s] %*d/%d %s  %.1f s", bar, width, clamped, total,
                         unit, absl::ToDoubleSeconds(elapsed));
}

void ProgressBar::Update(int done) {
  if (!enabled_) return;
  const absl::Time now = absl::Now();
  if (now - start_ < kShowAfter) return;
  if (done < total_ && now - last_draw_ < kRedrawEvery) return;
  last_draw_ = now;
  drawn_ = true;
  std::fprintf(out_, "\r%s\033[K",
               Render(done, total_, now - start_, unit_).c_str());
  std::fflush(out_);
}

void ProgressBar::Finish() {
  if (!drawn_) return;
  drawn_ = false;
  std::fprintf(out_, "\r\033[K");
  std::fflush(out_);
}

}  // namespace mugl::client
