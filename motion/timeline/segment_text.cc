#include "motion/timeline/segment_text.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace mugl {
namespace {

bool IsDecimal(absl::string_view text) {
  // Digits with at most one '.', and at least one digit: no signs, exponents,
  // "inf" or "nan", which absl::SimpleAtod would take.
  int digits = 0, dots = 0;
  for (char c : text) {
    if (absl::ascii_isdigit(c)) {
      ++digits;
    } else if (c == '.') {
      ++dots;
    } else {
      return false;
    }
  }
  return digits > 0 && dots <= 1;
}

}  // namespace

absl::StatusOr<SegmentText> ParseSegmentText(absl::string_view text,
                                             absl::string_view option) {
  const auto fail = [&](absl::string_view why) {
    return absl::InvalidArgumentError(
        absl::StrCat(option, " \"", text, "\": ", why));
  };
  SegmentText segment;
  absl::string_view class_part = text;
  absl::string_view duration;
  bool has_duration = false;
  if (const size_t colon = text.rfind(':'); colon != absl::string_view::npos) {
    class_part = text.substr(0, colon);
    duration = absl::StripAsciiWhitespace(text.substr(colon + 1));
    has_duration = true;
  }
  segment.class_text = std::string(absl::StripAsciiWhitespace(class_part));
  if (segment.class_text.empty()) {
    return fail(
        "give a class (an id or a name), then optionally :<duration>, e.g. "
        "\"hugging:3s\"");
  }
  if (!has_duration) return segment;
  if (duration.empty()) {
    return fail(
        "nothing after ':'; give a duration (4s, 4.5s or 2.5 for seconds, "
        "30f for frames) or leave the ':' out for the model's own length");
  }
  const std::string not_a_duration =
      absl::StrCat("\"", duration,
                   "\" is not a duration (4s, 4.5s or 2.5 for seconds, 30f "
                   "for frames)");
  const char unit = duration.back();
  if (unit == 'f' || unit == 'F') {
    const absl::string_view number = duration.substr(0, duration.size() - 1);
    int64_t frames = 0;
    if (!IsDecimal(number) || number.find('.') != absl::string_view::npos ||
        !absl::SimpleAtoi(number, &frames) ||
        frames > std::numeric_limits<int32_t>::max()) {
      return fail(not_a_duration);
    }
    if (frames == 0) return fail("a duration of 0 frames; give at least 1");
    segment.frames = static_cast<int>(frames);
    return segment;
  }
  absl::string_view number = duration;
  if (unit == 's' || unit == 'S') number.remove_suffix(1);
  double seconds = 0;
  if (!IsDecimal(number) || !absl::SimpleAtod(number, &seconds) ||
      !std::isfinite(seconds)) {
    return fail(not_a_duration);
  }
  if (seconds <= 0) return fail("a duration of 0 s; give a positive one");
  segment.seconds = seconds;
  return segment;
}

}  // namespace mugl
