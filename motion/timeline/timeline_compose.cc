#include "motion/timeline/timeline_compose.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/frame.h"
#include "motion/rotation.h"
#include "motion/status_macros.h"
#include "motion/timeline/timeline_geometry.h"
#include "motion/timeline/timeline_match.h"
#include "motion/timeline/timeline_plan.h"
#include "motion/timeline/timeline_track.h"
#include "motion/upsample.h"

namespace mugl {
namespace {

// Matching cost (m^2, as ContinuationCost) of the frames a clip loses to
// trimming, per fraction of the clip: a clip much longer than its piece
// loses the end of its action.
constexpr float kTrimWeight = 0.004f;
// ... and of a clip shorter than its piece, per fraction of the piece (the
// chain then needs one more clip, one more seam).
constexpr float kShortWeight = 0.02f;
// Where person 2's first idle clip stands when the timeline opens with a
// one-person segment: this far along the camera's x (right) of person 1.
constexpr float kIdlePartnerOffsetX = 1.0f;
// What ComposeTimeline accepts whatever the caller's TimelineLimits.
constexpr int kComposeMaxSegments = 1024;
constexpr double kComposeMaxSeconds = 3600;
// Chained clips aim at the length this share of the unused candidates reach.
constexpr double kChainLengthQuantile = 0.75;

// The native frames an output of `output_frames` frames needs.
int NativeFramesFor(int output_frames, int factor) {
  if (factor == 1) return output_frames;
  return (output_frames - 1 + factor - 1) / factor + 1;
}

int RoundDiv(int value, int factor) {
  return static_cast<int>(
      std::lround(static_cast<double>(value) / static_cast<double>(factor)));
}

absl::Status CheckCandidates(const std::vector<CandidateRequest>& plan,
                             const std::vector<std::vector<Motion>>& candidates,
                             const std::vector<int>& people_per_class,
                             int num_joints) {
  if (candidates.size() != plan.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("candidates: ", candidates.size(), " lists, the plan has ",
                     plan.size(), " requests"));
  }
  for (size_t r = 0; r < plan.size(); ++r) {
    const CandidateRequest& request = plan[r];
    const std::vector<Motion>& list = candidates[r];
    if (static_cast<int>(list.size()) != request.count) {
      return absl::InvalidArgumentError(
          absl::StrCat("candidates[", r, "]: ", list.size(),
                       " motions, the plan asks for ", request.count));
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const Motion& m = list[i];
      const std::string where = absl::StrCat("candidates[", r, "][", i, "]: ");
      if (m.class_id != request.class_id) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, "class ", m.class_id, ", expected ", request.class_id));
      }
      if (m.frame != CoordinateFrame::kCamera || m.upsampled) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, "must be native and in the camera frame"));
      }
      if (m.num_people != people_per_class[request.class_id] ||
          m.num_frames < 1) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, m.num_people, " people, ", m.num_frames, " frames"));
      }
      const size_t bodies = static_cast<size_t>(m.num_frames) * m.num_people;
      if (m.rotations.size() != bodies * num_joints * 4 ||
          m.joints.size() != bodies * num_joints * 3 ||
          m.trajectory.size() != bodies * 3) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, "needs joints, trajectory and rotations of ", m.num_frames,
            " frames, ", m.num_people, " people and ", num_joints, " joints"));
      }
    }
  }
  return absl::OkStatus();
}

// The length most unused candidates reach (chained pieces aim at it).
int ChainLength(const std::vector<Motion>& pool,
                const std::vector<char>& used) {
  std::vector<int> lengths;
  for (size_t c = 0; c < pool.size(); ++c) {
    if (!used[c]) lengths.push_back(pool[c].num_frames);
  }
  std::sort(lengths.begin(), lengths.end());
  const size_t at = static_cast<size_t>(
      std::floor((1.0 - kChainLengthQuantile) * (lengths.size() - 1)));
  return std::max(1, lengths[lengths.size() - 1 - at]);
}

// Fills `frames` native frames (-1: one clip of its own length) of one
// segment from `pool`: clip person 0 into tracks[first], and with `pair`
// clip person 1 into tracks[1] under the same placement. `anchor`, when not
// null, is where an empty track's first clip puts its root (horizontally);
// otherwise an empty track keeps the clip where the model put it. Returns the
// frames filled.
int FillSegment(const Skeleton& skeleton, const std::vector<Motion>& pool,
                int frames, bool pair, int first, const float* anchor,
                const BlendWindows& windows, std::vector<PersonTrack>* tracks,
                std::vector<TimelineSeam>* seams) {
  const int J = skeleton.num_joints();
  std::vector<char> used(pool.size(), 0);
  const bool own_length = frames < 0;
  int remaining = own_length ? 1 : frames;
  int filled = 0;
  while (remaining > 0) {
    if (std::find(used.begin(), used.end(), 0) == used.end()) {
      std::fill(used.begin(), used.end(), 0);  // a long chain reuses clips
    }
    int target = remaining;
    if (!own_length) {
      const int cap = ChainLength(pool, used);
      const int pieces = (remaining + cap - 1) / cap;
      target = (remaining + pieces - 1) / pieces;
    }
    PersonTrack& track = (*tracks)[first];
    const TrackEnd end = ComputeTrackEnd(skeleton, track);
    TrackEnd partner_end;
    if (pair) partner_end = ComputeTrackEnd(skeleton, (*tracks)[1]);
    int best = -1;
    float best_cost = std::numeric_limits<float>::infinity();
    Placement best_placement, best_partner;
    for (size_t c = 0; c < pool.size(); ++c) {
      if (used[c]) continue;
      const Motion& clip = pool[c];
      Placement placement, partner;
      float cost = 0;
      if (end.present) {
        placement = PlacementOnto(clip, 0, end);
        cost += ContinuationCost(clip, 0, placement, end, J);
        partner = placement;
        if (pair && partner_end.present) {
          // The cost of the clip's own relative placement; the placement
          // then caps what the blend must take up.
          cost += ContinuationCost(clip, 1, placement, partner_end, J);
          partner = PartnerPlacement(clip, placement, partner_end,
                                     kPartnerMaxOffset, kPartnerMaxTurn);
        }
      } else if (anchor != nullptr) {
        for (int k = 0; k < 3; ++k) placement.pivot[k] = clip.joints[k];
        placement.shift[0] = anchor[0] - clip.joints[0];
        placement.shift[2] = anchor[2] - clip.joints[2];
      }
      if (!own_length) {
        const int L = clip.num_frames;
        if (L >= target) {
          cost += kTrimWeight * static_cast<float>(L - target) /
                  static_cast<float>(L);
        } else {
          cost += kShortWeight * static_cast<float>(target - L) /
                  static_cast<float>(target);
        }
      }
      if (cost < best_cost) {
        best_cost = cost;
        best = static_cast<int>(c);
        best_placement = placement;
        best_partner = partner;
      }
    }
    used[best] = 1;
    const Motion& clip = pool[best];
    const int use =
        own_length ? clip.num_frames : std::min(clip.num_frames, target);
    if (track.num_frames > 0) seams->push_back({first, track.num_frames});
    if (pair && (*tracks)[1].num_frames > 0) {
      seams->push_back({1, (*tracks)[1].num_frames});
    }
    AppendPlacedPiece(skeleton, clip, 0, use, best_placement, windows, &track);
    if (pair) {
      AppendPlacedPiece(skeleton, clip, 1, use, best_partner, windows,
                        &(*tracks)[1]);
    }
    filled += use;
    remaining = own_length ? 0 : remaining - use;
  }
  return filled;
}

// The composed tracks as a native camera-frame Motion with joints by FK.
Motion TracksToMotion(const Skeleton& skeleton,
                      const std::vector<PersonTrack>& tracks) {
  const int J = skeleton.num_joints();
  const int P = static_cast<int>(tracks.size());
  const int N = tracks[0].num_frames;
  Motion m;
  m.num_people = P;
  m.num_frames = N;
  m.frame = CoordinateFrame::kCamera;
  const size_t bodies = static_cast<size_t>(N) * P;
  m.rotations.resize(bodies * J * 4);
  m.trajectory.resize(bodies * 3);
  m.joints.resize(bodies * J * 3);
  for (int t = 0; t < N; ++t) {
    for (int p = 0; p < P; ++p) {
      const size_t slot = static_cast<size_t>(t) * P + p;
      const PersonTrack& track = tracks[p];
      std::copy_n(&track.rotations[static_cast<size_t>(t) * J * 4], J * 4,
                  &m.rotations[slot * J * 4]);
      std::copy_n(&track.translations[static_cast<size_t>(t) * 3], 3,
                  &m.trajectory[slot * 3]);
      TrackJoints(skeleton, track, t, &m.joints[slot * J * 3]);
    }
  }
  return m;
}

}  // namespace

absl::StatusOr<Timeline> ComposeTimeline(
    const TimelineSpec& spec, const Skeleton& camera_skeleton,
    const std::vector<int>& people_per_class,
    const std::vector<std::vector<Motion>>& candidates) {
  return ComposeTimelineWithOptions(spec, camera_skeleton, people_per_class,
                                    candidates, TimelineComposeOptions{});
}

absl::StatusOr<Timeline> ComposeTimelineWithOptions(
    const TimelineSpec& spec, const Skeleton& camera_skeleton,
    const std::vector<int>& people_per_class,
    const std::vector<std::vector<Motion>>& candidates,
    const TimelineComposeOptions& options) {
  // The caller's limits were checked before the candidates were made; these
  // only bound the memory a direct call can ask for.
  MUGL_RETURN_IF_ERROR(ValidateTimelineSpec(
      spec, TimelineLimits{kComposeMaxSegments, kComposeMaxSeconds},
      static_cast<int>(people_per_class.size())));
  const int J = camera_skeleton.num_joints();
  if (J < 3) {
    return absl::InvalidArgumentError(
        "ComposeTimeline: the skeleton needs its hips (joints 1 and 2)");
  }
  const std::vector<CandidateRequest> plan =
      PlanTimelineCandidates(spec, people_per_class);
  MUGL_RETURN_IF_ERROR(CheckCandidates(plan, candidates, people_per_class, J));

  const int P = TimelinePeople(spec, people_per_class);
  const int factor = spec.options.upsample ? kTimelineUpsampleFactor : 1;
  const int S = static_cast<int>(spec.segments.size());
  const BlendWindows windows = options.windows;
  std::vector<PersonTrack> tracks(P);
  std::vector<TimelineSeam> native_seams;
  Timeline timeline;
  int output_start = 0;  // B_s: the segment's first output frame
  size_t request = 0;
  for (int s = 0; s < S; ++s) {
    const TimelineSegment& segment = spec.segments[s];
    const bool last = s == S - 1;
    const int native_start = tracks[0].num_frames;  // round(B_s / factor)
    const int requested = SegmentOutputFrames(segment, spec.options);
    const std::vector<Motion>& own = candidates[request++];
    const bool pair = P == 2 && people_per_class[segment.class_id] == 2;
    int output_end = 0;
    int native_frames = 0;
    if (requested > 0) {
      output_end = output_start + requested;
      native_frames = (last ? NativeFramesFor(output_end, factor)
                            : RoundDiv(output_end, factor)) -
                      native_start;
      FillSegment(camera_skeleton, own, native_frames, pair, 0, nullptr,
                  windows, &tracks, &native_seams);
    } else {
      native_frames = FillSegment(camera_skeleton, own, -1, pair, 0, nullptr,
                                  windows, &tracks, &native_seams);
      output_end = last ? (native_start + native_frames - 1) * factor + 1
                        : output_start + native_frames * factor;
    }
    if (P == 2 && !pair) {
      // Person 2 idles through a one-person segment.
      if (request >= plan.size() || !plan[request].idle_partner) {
        return absl::InternalError(
            "ComposeTimeline: the plan has no idle "
            "clips for a one-person segment");
      }
      const std::vector<Motion>& idle = candidates[request++];
      float anchor[kMaxJoints * 3];
      const float* anchor_root = nullptr;
      if (tracks[1].num_frames == 0) {
        TrackJoints(camera_skeleton, tracks[0], native_start, anchor);
        anchor[0] += kIdlePartnerOffsetX;
        anchor_root = anchor;
      }
      FillSegment(camera_skeleton, idle, native_frames, false, 1, anchor_root,
                  windows, &tracks, &native_seams);
    }
    if (P == 2 && tracks[1].num_frames != tracks[0].num_frames) {
      return absl::InternalError(
          "ComposeTimeline: the people's tracks differ "
          "in length");
    }
    timeline.segments.push_back(TimelineSegmentRange{
        segment.class_id, output_start, output_end - output_start});
    output_start = output_end;
  }

  std::stable_sort(native_seams.begin(), native_seams.end(),
                   [](const TimelineSeam& a, const TimelineSeam& b) {
                     return a.person != b.person ? a.person < b.person
                                                 : a.frame < b.frame;
                   });
  for (TimelineSeam& seam : native_seams) seam.frame *= factor;
  timeline.seams = std::move(native_seams);
  Motion& m = timeline.motion;
  m = TracksToMotion(camera_skeleton, tracks);
  m.index = 0;
  m.seed = spec.seed;
  m.class_id = spec.segments[0].class_id;
  m.viewpoint = spec.viewpoint;
  m.fps = static_cast<float>(kTimelineNativeFps);
  if (!candidates.empty() && !candidates[0].empty()) {
    m.fps = candidates[0][0].fps;
  }
  if (spec.options.upsample) {
    MUGL_RETURN_IF_ERROR(UpsampleMotion(camera_skeleton, factor, &m));
    m.upsampled = true;
    // Trim to the requested total.
    const int total = output_start;
    if (total < m.num_frames) {
      const size_t bodies = static_cast<size_t>(total) * P;
      m.num_frames = total;
      m.rotations.resize(bodies * J * 4);
      m.trajectory.resize(bodies * 3);
      m.joints.resize(bodies * J * 3);
    }
  }
  if (spec.options.frame == CoordinateFrame::kYUpCentered) {
    MUGL_RETURN_IF_ERROR(ConvertMotionFrame(&m, camera_skeleton));
  }
  if (!spec.options.include_rotations) {
    m.rotations.clear();
    m.rotations.shrink_to_fit();
  }
  return timeline;
}

}  // namespace mugl
