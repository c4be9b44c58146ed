// What a timeline request asks for (issue 24): a list of action segments,
// each a class and an optional duration, with the seed, viewpoint and output
// options of the whole scene; the limits a server puts on it; and the
// arithmetic that turns durations into frames.
//
// Callers: the timeline planner and composer (timeline_plan.h,
// timeline_compose.h), model/timeline_generator.h, and later the server's
// request validation. Value types and pure functions; thread-safe.
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_SPEC_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_SPEC_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "motion/motion.h"

namespace mugl {

// The native frame rate of the published model (Manifest::fps) and the
// generator's upsampling factor (OutputOptions::upsample): what durations in
// seconds are converted with before any candidate exists.
inline constexpr double kTimelineNativeFps = 7.5;
inline constexpr int kTimelineUpsampleFactor = 4;
// The model's window: no candidate is longer than this many native frames.
inline constexpr int kTimelineModelWindow = 64;

struct TimelineSegment {
  int class_id = 0;
  // The segment's duration: seconds (> 0), or frames of the output (> 0, at
  // the output's frame rate: 7.5 fps native, 30 fps upsampled). Neither (0 and
  // 0): the length of the model's own clip that is chosen for it.
  double seconds = 0;
  int frames = 0;
};

struct TimelineSpec {
  std::vector<TimelineSegment> segments;
  uint64_t seed = 0;
  int viewpoint = 0;
  OutputOptions options;
};

struct TimelineLimits {
  int max_segments = 16;
  // Total duration; a segment of the model's own length counts as the
  // model's window (64 native frames, 8.5 s).
  double max_seconds = 120;
};

// InvalidArgument naming the first bad field ("segments[2]: duration -1 s is
// not positive"): no segments or more than limits.max_segments, a class id
// outside 0 .. num_classes-1, both seconds and frames given, a non-finite,
// negative or zero-frame duration, or a total above limits.max_seconds.
absl::Status ValidateTimelineSpec(const TimelineSpec& spec,
                                  const TimelineLimits& limits,
                                  int num_classes);

// Frames per second of the output: kTimelineNativeFps, times
// kTimelineUpsampleFactor when options.upsample.
double TimelineOutputFps(const OutputOptions& options);

// The segment's duration in output frames (seconds rounded to the nearest
// output frame, at least 1), or 0 for the model's own length.
int SegmentOutputFrames(const TimelineSegment& segment,
                        const OutputOptions& options);

// The same in native frames (output frames / the upsampling factor, rounded,
// at least 1), or 0 for the model's own length. An estimate for planning:
// the composer places segment boundaries on cumulative output frames.
int SegmentNativeFramesEstimate(const TimelineSegment& segment,
                                const OutputOptions& options);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_SPEC_H_
