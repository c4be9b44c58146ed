#include "motion/timeline/timeline_spec.h"

#include <algorithm>
#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl {

double TimelineOutputFps(const OutputOptions& options) {
  return kTimelineNativeFps * (options.upsample ? kTimelineUpsampleFactor : 1);
}

int SegmentOutputFrames(const TimelineSegment& segment,
                        const OutputOptions& options) {
  if (segment.frames > 0) return segment.frames;
  if (segment.seconds > 0) {
    const double frames =
        std::round(segment.seconds * TimelineOutputFps(options));
    return static_cast<int>(std::max(1.0, std::min(frames, 1e9)));
  }
  return 0;
}

int SegmentNativeFramesEstimate(const TimelineSegment& segment,
                                const OutputOptions& options) {
  const int out = SegmentOutputFrames(segment, options);
  if (out == 0) return 0;
  if (!options.upsample) return out;
  return std::max(1, static_cast<int>(std::lround(static_cast<double>(out) /
                                                  kTimelineUpsampleFactor)));
}

absl::Status ValidateTimelineSpec(const TimelineSpec& spec,
                                  const TimelineLimits& limits,
                                  int num_classes) {
  const int n = static_cast<int>(spec.segments.size());
  if (n == 0) {
    return absl::InvalidArgumentError(
        "segments: at least one segment is required");
  }
  if (n > limits.max_segments) {
    return absl::InvalidArgumentError(absl::StrCat(
        "segments: ", n, " segments, at most ", limits.max_segments));
  }
  const double output_fps = TimelineOutputFps(spec.options);
  // One native frame: the shortest segment the composer can give its own
  // frames (4 output frames when upsampled).
  const double min_seconds = 1.0 / kTimelineNativeFps;
  double total_seconds = 0;
  for (int i = 0; i < n; ++i) {
    const TimelineSegment& s = spec.segments[i];
    const std::string where = absl::StrCat("segments[", i, "]: ");
    if (s.class_id < 0 || s.class_id >= num_classes) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "unknown class id ", s.class_id, " (the model has ",
          num_classes, " classes: 0 .. ", num_classes - 1, ")"));
    }
    if (!std::isfinite(s.seconds)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "duration ", s.seconds, " s is not finite"));
    }
    if (s.seconds < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "duration ", s.seconds, " s is not positive"));
    }
    if (s.frames < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "duration ", s.frames, " frames is not positive"));
    }
    if (s.seconds > 0 && s.frames > 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "give seconds or frames, not both (", s.seconds,
                       " s and ", s.frames, " frames)"));
    }
    double seconds = 0;
    if (s.frames > 0) {
      seconds = s.frames / output_fps;
    } else if (s.seconds > 0) {
      seconds = s.seconds;
    } else {
      seconds = kTimelineModelWindow / kTimelineNativeFps;
    }
    if (seconds + 1e-9 < min_seconds) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "duration ", seconds, " s is shorter than one native frame (",
          min_seconds, " s)"));
    }
    if (seconds > limits.max_seconds) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "duration ", seconds, " s is longer than the limit of ",
          limits.max_seconds, " s"));
    }
    total_seconds += seconds;
  }
  if (total_seconds > limits.max_seconds + 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat("segments: ", total_seconds, " s in total, at most ",
                     limits.max_seconds,
                     " s (a segment of the model's own "
                     "length counts as ",
                     kTimelineModelWindow / kTimelineNativeFps, " s)"));
  }
  return absl::OkStatus();
}

}  // namespace mugl
