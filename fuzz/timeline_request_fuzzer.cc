// Fuzzes the timeline request path: a body as POST /v1/timelines:generate
// receives it, through protobuf's JSON parser (unknown fields refused), the
// server's validation against a loaded model (ValidateTimelineRequest:
// errors are INVALID_ARGUMENT with a message naming the field) and, for
// requests it accepts, the plan, the candidates, the composition and the
// split into TimelinePart messages, whose frames and segment ranges must
// add up. Limits are small (4 segments, 20 s) so that each accepted input
// composes in milliseconds. The model is a small random checkpoint with the
// published architecture, built once.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "fuzz/fuzz_json_body.h"
#include "fuzz/fuzz_model.h"
#include "model/timeline_generator.h"
#include "motion/timeline/timeline_plan.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/timeline_parts.h"
#include "server/core/timeline_request.h"
#include "server/http/http_json.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  mugl::fuzz::QuietProtobufLog();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mugl::v1::GenerateTimelineRequest request;
  if (!mugl::fuzz::ParseFuzzedJsonBody(data, size, &request)) return 0;
  const mugl::server::LoadedModel& model = mugl::fuzz::FuzzModel();
  mugl::server::RequestLimits limits;
  limits.max_timeline_segments = 4;
  limits.max_timeline_seconds = 20;
  absl::StatusOr<mugl::TimelineSpec> spec =
      mugl::server::ValidateTimelineRequest(request, model, limits,
                                            [] { return uint64_t{7}; });
  if (!spec.ok()) {
    mugl::fuzz::CheckRefusal(spec.status());
    return 0;
  }
  mugl::TimelineLimits timeline_limits;
  timeline_limits.max_segments = limits.max_timeline_segments;
  timeline_limits.max_seconds = limits.max_timeline_seconds;
  absl::StatusOr<mugl::Timeline> timeline =
      mugl::GenerateTimeline(*model.generator, *spec, timeline_limits);
  if (!timeline.ok()) std::abort();  // a validated spec always composes
  mugl::server::TimelineJob job;
  job.spec = *spec;
  // The model lives for the process: a shared_ptr that does not own it.
  job.model = std::shared_ptr<const mugl::server::LoadedModel>(
      &model, [](const mugl::server::LoadedModel*) {});
  const std::vector<mugl::v1::TimelinePart> parts =
      mugl::server::TimelineToParts(*timeline, job, 64);
  int frames = 0;
  for (const mugl::v1::TimelinePart& part : parts) {
    if (part.first_frame() != frames) std::abort();
    frames += part.motion().num_frames();
  }
  if (frames != timeline->motion.num_frames) std::abort();
  int covered = 0;
  for (const mugl::TimelineSegmentRange& range : timeline->segments) {
    if (range.first_frame != covered || range.num_frames < 1) std::abort();
    covered += range.num_frames;
  }
  if (covered != frames || timeline->segments.size() != spec->segments.size()) {
    std::abort();
  }
  return 0;
}
