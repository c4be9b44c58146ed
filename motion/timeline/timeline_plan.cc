#include "motion/timeline/timeline_plan.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace mugl {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Candidates for a segment of `native_frames` (0: the model's own length).
int CandidateCount(int native_frames, int base, int per_clip) {
  int clips = 1;
  if (native_frames > 0) {
    clips = std::max(1, (native_frames + kTimelineTypicalClipFrames - 1) /
                            kTimelineTypicalClipFrames);
  }
  const int64_t count = base + static_cast<int64_t>(per_clip) * (clips - 1);
  return static_cast<int>(std::min<int64_t>(count, kTimelineMaxCandidates));
}

int PeopleOf(const std::vector<int>& people_per_class, int class_id) {
  if (class_id < 0 || class_id >= static_cast<int>(people_per_class.size())) {
    return 1;
  }
  return people_per_class[class_id];
}

}  // namespace

OutputOptions TimelineCandidateOptions() {
  OutputOptions options;
  options.frame = CoordinateFrame::kCamera;
  options.upsample = false;
  options.include_rotations = true;
  return options;
}

int TimelinePeople(const TimelineSpec& spec,
                   const std::vector<int>& people_per_class) {
  for (const TimelineSegment& s : spec.segments) {
    if (PeopleOf(people_per_class, s.class_id) >= 2) return 2;
  }
  return 1;
}

int TimelineIdleClass(const std::vector<int>& people_per_class) {
  if (PeopleOf(people_per_class, kTimelineIdleClass) == 1 &&
      kTimelineIdleClass < static_cast<int>(people_per_class.size())) {
    return kTimelineIdleClass;
  }
  for (size_t c = 0; c < people_per_class.size(); ++c) {
    if (people_per_class[c] == 1) return static_cast<int>(c);
  }
  return -1;
}

uint64_t TimelineCandidateSeed(uint64_t spec_seed, int segment,
                               bool idle_partner) {
  const uint64_t slot =
      2 * static_cast<uint64_t>(segment) + (idle_partner ? 1 : 0) + 1;
  return SplitMix64(spec_seed + 0x9E3779B97F4A7C15ULL * slot);
}

std::vector<CandidateRequest> PlanTimelineCandidates(
    const TimelineSpec& spec, const std::vector<int>& people_per_class) {
  std::vector<CandidateRequest> plan;
  const bool two_people = TimelinePeople(spec, people_per_class) == 2;
  const int idle_class = TimelineIdleClass(people_per_class);
  for (size_t i = 0; i < spec.segments.size(); ++i) {
    const TimelineSegment& s = spec.segments[i];
    const int segment = static_cast<int>(i);
    const int native = SegmentNativeFramesEstimate(s, spec.options);
    plan.push_back(CandidateRequest{
        segment, s.class_id, TimelineCandidateSeed(spec.seed, segment, false),
        CandidateCount(native, kTimelineBaseCandidates,
                       kTimelineCandidatesPerChainedClip),
        false});
    if (two_people && PeopleOf(people_per_class, s.class_id) == 1 &&
        idle_class >= 0) {
      // An own-length segment lasts one clip of the window at most.
      const int idle_frames = native > 0 ? native : kTimelineModelWindow;
      plan.push_back(CandidateRequest{
          segment, idle_class, TimelineCandidateSeed(spec.seed, segment, true),
          CandidateCount(idle_frames, kTimelineIdleBaseCandidates,
                         kTimelineIdlePerChainedClip),
          true});
    }
  }
  return plan;
}

int64_t TimelineMotionCost(const std::vector<CandidateRequest>& plan) {
  int64_t total = 0;
  for (const CandidateRequest& r : plan) total += r.count;
  return total;
}

}  // namespace mugl
