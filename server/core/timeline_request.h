// Turns a GenerateTimelineRequest into what the timeline call runs: pins the
// model version its selectors name (model_selection.h), checks every segment
// against that model and the server's limits (ValidateTimelineRequest: the
// message names the segment and field, e.g. "segments[2].seconds: ..."), and
// plans the candidate motions the composer needs (motion/timeline/
// timeline_plan.h), whose total is what admission counts.
//
// Who may call it: TimelineCall (timeline_call.h) for both edges, and tests.
// Stateless; thread-safe.
#ifndef MUGL_SERVER_CORE_TIMELINE_REQUEST_H_
#define MUGL_SERVER_CORE_TIMELINE_REQUEST_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "motion/timeline/timeline_plan.h"
#include "motion/timeline/timeline_spec.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/request_validation.h"
#include "server/models/loaded_model.h"
#include "server/models/model_registry.h"
#include "server/ops/metrics.h"

namespace mugl::server {

// A validated timeline: its pinned model, the spec, and the plan.
struct TimelineJob {
  std::shared_ptr<const LoadedModel> model;  // not null
  TimelineSpec spec;
  std::vector<CandidateRequest> plan;
  int64_t motion_cost = 0;  // TimelineMotionCost(plan)
};

// The spec of `request` for `model`: classes resolved (by id or name),
// durations, viewpoint and frame checked, seed 0 replaced by pick_seed().
// InvalidArgument whose message starts with the field ("segments: ...",
// "segments[1].class_name: ...", "segments[0].seconds: ...", "viewpoint:
// ...").
absl::StatusOr<TimelineSpec> ValidateTimelineRequest(
    const v1::GenerateTimelineRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed);

// Select + validate + plan. UNAVAILABLE while no model is loaded; NOT_FOUND
// for a model or version not served; InvalidArgument as above. Counts the
// call on its version (mugl_model_calls_total).
absl::StatusOr<TimelineJob> PrepareTimeline(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateTimelineRequest& request, ServerMetrics* metrics);

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_TIMELINE_REQUEST_H_
