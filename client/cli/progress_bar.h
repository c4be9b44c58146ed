// A one-line progress bar for long generations, drawn on a terminal stream
// (stderr) and redrawn in place:
//
//   [##########..........]  128/256 motions  1.4 s
//
// It appears only when the stream is a terminal and the work has run for a
// moment (short calls print nothing), redraws at most 10 times a second, and
// erases itself on Finish.
//
// Who may call it: the generate command, from one thread. Not thread-safe.
#ifndef MUGL_CLIENT_CLI_PROGRESS_BAR_H_
#define MUGL_CLIENT_CLI_PROGRESS_BAR_H_

#include <cstdio>
#include <string>

#include "absl/time/time.h"

namespace mugl::client {

class ProgressBar {
 public:
  // Draws to `out` when `enabled` (callers pass isatty(fileno(out))).
  ProgressBar(std::FILE* out, bool enabled, int total, std::string unit);
  ~ProgressBar();  // Finish()
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // `done` of `total` are finished.
  void Update(int done);
  // Erases the bar (if drawn). Idempotent.
  void Finish();

  // The text of the bar for `done` of `total` after `elapsed`, without the
  // carriage return; 20 cells wide.
  static std::string Render(int done, int total, absl::Duration elapsed,
                            const std::string& unit);

 private:
  std::FILE* const out_;
  const bool enabled_;
  const int total_;
  const std::string unit_;
  const absl::Time start_;
  absl::Time last_draw_ = absl::InfinitePast();
  bool drawn_ = false;
};

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_PROGRESS_BAR_H_
