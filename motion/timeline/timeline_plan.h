// Phase one of a timeline (issue 24): which candidate motions to ask the
// model for. One request per segment for its own clips, plus, in a
// two-person timeline, one per one-person segment for person 2's idle clips
// (docs/timelines.md, "Person 2 in a one-person segment"). The server runs
// these requests through its batcher (or model/timeline_generator.h runs them
// in process), then hands the motions to ComposeTimeline (timeline_compose.h)
// in plan order.
//
// Every request is generated NATIVE, in the CAMERA frame, WITH rotations:
// Generator::GenerateRequest(class_id, seed, count, spec.viewpoint,
// TimelineCandidateOptions()).
//
// Callers: timeline_compose.cc (which re-plans to check what it is given),
// model/timeline_generator.cc, the server. Pure functions; thread-safe.
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_PLAN_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_PLAN_H_

#include <cstdint>
#include <vector>

#include "motion/motion.h"
#include "motion/timeline/timeline_spec.h"

namespace mugl {

// The calm one-person class person 2's idle clips come from ("shake head" in
// the published class table, chosen by measurement: docs/timelines.md). A
// model whose class table has another person count there uses its first
// one-person class instead.
inline constexpr int kTimelineIdleClass = 36;

// Candidates per request: kTimelineBaseCandidates for a segment's first
// clip, and kTimelineCandidatesPerChainedClip more for each further clip a
// duration needs, at kTimelineTypicalClipFrames native frames a clip (the
// published model's median length); at most kTimelineMaxCandidates.
inline constexpr int kTimelineBaseCandidates = 32;
inline constexpr int kTimelineCandidatesPerChainedClip = 16;
inline constexpr int kTimelineIdleBaseCandidates = 8;
inline constexpr int kTimelineIdlePerChainedClip = 8;
inline constexpr int kTimelineTypicalClipFrames = 16;
inline constexpr int kTimelineMaxCandidates = 256;

struct CandidateRequest {
  int segment = 0;   // index into TimelineSpec::segments
  int class_id = 0;  // the class to generate
  uint64_t seed = 0;
  int count = 0;  // motions 0 .. count-1 of (class_id, seed)
  // False: the segment's own clips. True: idle clips for person 2 while a
  // one-person segment plays in a two-person timeline.
  bool idle_partner = false;
};

// Options every candidate is generated with: native, camera frame, rotations.
OutputOptions TimelineCandidateOptions();

// Whether the timeline has two people (any segment's class has two).
int TimelinePeople(const TimelineSpec& spec,
                   const std::vector<int>& people_per_class);

// The idle class for `people_per_class` (kTimelineIdleClass if it has one
// person, else the first one-person class; -1 if there is none).
int TimelineIdleClass(const std::vector<int>& people_per_class);

// The seed of a request: SplitMix64 of the request seed plus the golden-ratio
// increment times (2 * segment + idle_partner + 1), so every (segment, role)
// has its own stream and the same spec always gives the same seeds.
uint64_t TimelineCandidateSeed(uint64_t spec_seed, int segment,
                               bool idle_partner);

// The requests, segment by segment (its own, then its idle one). `spec` must
// be valid (ValidateTimelineSpec) and its class ids index people_per_class.
std::vector<CandidateRequest> PlanTimelineCandidates(
    const TimelineSpec& spec, const std::vector<int>& people_per_class);

// The motions the plan generates in all (what admission counts).
int64_t TimelineMotionCost(const std::vector<CandidateRequest>& plan);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_PLAN_H_
