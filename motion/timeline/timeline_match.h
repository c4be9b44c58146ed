// Motion matching for timelines: where a candidate clip must be put to
// continue a track (its first frame's heading turned to the track's
// extrapolated heading about the vertical axis, its root moved horizontally
// onto the track's extrapolated root), and how well it then continues it:
// the mean squared distance of every joint of its first frame from the
// track's extrapolated joints (pose, and for person 2 the relative placement
// of the two people) plus the weighted mean squared difference of the joint
// velocities (docs/timelines.md, "Matching").
//
// Callers: timeline_compose.cc (and tests). Pure functions; thread-safe.
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_MATCH_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_MATCH_H_

#include "motion/motion.h"
#include "motion/timeline/timeline_geometry.h"
#include "motion/timeline/timeline_track.h"

namespace mugl {

// Weight of the velocity term (velocities in metres per native frame): an
// error in velocity moves the blended clip by about window / 3 times as much
// as the same error in position, so about (8 / 3)^2 for the default window
// (8 measured a little better than 4: docs/timelines.md).
inline constexpr float kMatchVelocityWeight = 8.0f;

// The placement that puts person `person` of `clip` at frame 0 onto `end`
// (which must be present): yaw so its heading becomes end.heading_next, and a
// horizontal shift of its root onto end.root_next (the height is kept: the
// seam blend takes up a difference).
Placement PlacementOnto(const Motion& clip, int person, const TrackEnd& end);

// Person 2 of a two-person clip follows person 1's placement, so the pair
// keeps the clip's own relative placement, except where that would leave
// person 2 more than `max_offset` metres (horizontally) or `max_turn`
// radians (heading) from where its own track was going: the excess is taken
// up by moving and turning person 2's part of the clip (about its root), so
// the seam blend never slides or spins a person further than that (5 cm and
// 0.3 rad: docs/timelines.md, "Two people").
inline constexpr float kPartnerMaxOffset = 0.05f;
inline constexpr float kPartnerMaxTurn = 0.3f;
Placement PartnerPlacement(const Motion& clip, const Placement& first,
                           const TrackEnd& partner_end, float max_offset,
                           float max_turn);

// The cost of person `person` of `clip`, placed by `placement`, continuing
// `end` (present): mean over joints of |placed joint - extrapolated joint|^2
// at frame 0 plus kMatchVelocityWeight times the mean of |placed step -
// last step|^2 (frames 0 -> 1 against the track's last two), in m^2.
float ContinuationCost(const Motion& clip, int person,
                       const Placement& placement, const TrackEnd& end,
                       int num_joints);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_MATCH_H_
