#include "server/core/timeline_request.h"

#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/core/model_selection.h"

namespace mugl::server {

absl::StatusOr<TimelineSpec> ValidateTimelineRequest(
    const v1::GenerateTimelineRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed) {
  if (request.segments_size() < 1) {
    return absl::InvalidArgumentError("segments: give at least one segment");
  }
  if (request.segments_size() > limits.max_timeline_segments) {
    return absl::InvalidArgumentError(
        absl::StrCat("segments: ", request.segments_size(),
                     " segments, more than the ", limits.max_timeline_segments,
                     " this server allows (--max_timeline_segments)"));
  }
  TimelineSpec spec;
  for (int i = 0; i < request.segments_size(); ++i) {
    const v1::TimelineSegment& in = request.segments(i);
    const std::string prefix = absl::StrCat("segments[", i, "].");
    absl::StatusOr<int> class_id = ResolveRequestClass(
        in.action_case() == v1::TimelineSegment::kClassId, in.class_id(),
        in.action_case() == v1::TimelineSegment::kClassName, in.class_name(),
        model, limits, prefix);
    if (!class_id.ok()) return class_id.status();
    if (in.seconds() != 0 && in.frames() != 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(prefix, "seconds and ", prefix,
                       "frames: give one of them, not both"));
    }
    if (!std::isfinite(in.seconds()) || in.seconds() < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          prefix, "seconds: ", in.seconds(), " is not a positive duration"));
    }
    if (in.frames() < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          prefix, "frames: ", in.frames(), " is not a positive duration"));
    }
    if (in.seconds() > limits.max_timeline_seconds) {
      return absl::InvalidArgumentError(
          absl::StrCat(prefix, "seconds: ", in.seconds(),
                       " s is longer than the ", limits.max_timeline_seconds,
                       " s a timeline may last (--max_timeline_seconds)"));
    }
    TimelineSegment segment;
    segment.class_id = *class_id;
    segment.seconds = in.seconds();
    segment.frames = in.frames();
    spec.segments.push_back(segment);
  }
  absl::Status output = ValidateOutputFields(
      request.viewpoint(), request.frame(), request.upsample(),
      request.include_rotations(), model, &spec.viewpoint, &spec.options);
  if (!output.ok()) return output;
  TimelineLimits timeline_limits;
  timeline_limits.max_segments = limits.max_timeline_segments;
  timeline_limits.max_seconds = limits.max_timeline_seconds;
  absl::Status checked = ValidateTimelineSpec(spec, timeline_limits,
                                              model.generator->num_classes());
  if (!checked.ok()) return checked;
  spec.seed = request.seed() != 0 ? request.seed() : pick_seed();
  return spec;
}

absl::StatusOr<TimelineJob> PrepareTimeline(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateTimelineRequest& request, ServerMetrics* metrics) {
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      SelectModel(registry, request.model(), request.model_version());
  if (!model.ok()) return model.status();
  absl::StatusOr<TimelineSpec> spec =
      ValidateTimelineRequest(request, **model, limits, &PickRandomSeed);
  if (!spec.ok()) return spec.status();
  TimelineJob job;
  job.model = *std::move(model);
  job.spec = *std::move(spec);
  job.plan =
      PlanTimelineCandidates(job.spec, job.model->manifest().class_num_people);
  job.motion_cost = TimelineMotionCost(job.plan);
  if (metrics != nullptr) {
    metrics->RecordVersionCall(job.model->name, job.model->version);
  }
  return job;
}

}  // namespace mugl::server
