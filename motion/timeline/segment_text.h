// A timeline segment as the command lines write it (issue 24):
// "<class>[:<duration>]", e.g. "walking towards:4s", "shaking hands",
// "hugging:3.5", "42:30f". The class is left as text (an id or a name, for
// the caller to resolve against its model's classes); the duration is
// seconds ("4s", "4.5s", or a bare number "2.5"), frames of the output
// ("30f"), or absent (the model's own length). The text after the last ':'
// is the duration, so a class name cannot contain ':' (none does).
//
// Callers: mugl-client's timeline command and mugl-sample's --segment. Pure;
// thread-safe.
#ifndef MUGL_MOTION_TIMELINE_SEGMENT_TEXT_H_
#define MUGL_MOTION_TIMELINE_SEGMENT_TEXT_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

struct SegmentText {
  std::string class_text;  // surrounding whitespace removed; not empty
  // As TimelineSegment: at most one is set (> 0); neither: own length.
  double seconds = 0;
  int frames = 0;
};

// InvalidArgument whose message names the option and the text, e.g.
// `--segment "hugging:3x": "3x" is not a duration (4s, 4.5s or 2.5 for
// seconds, 30f for frames)`: an empty class, an empty duration after ':', a
// duration that is not a finite positive number of seconds or a positive
// whole number of frames (at most 2^31 - 1).
absl::StatusOr<SegmentText> ParseSegmentText(
    absl::string_view text, absl::string_view option = "--segment");

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_SEGMENT_TEXT_H_
