// Checks a GenerateRequest's fields against the pinned model and the
// server's request limits, and resolves them into the GenerationRequest the
// batcher takes (batching/generation_job.h). Field ranges and --max_count are
// checked here; what comes before (admission, the model and version
// selectors) is core/generate_call.h's and core/model_selection.h's, and the
// transport's own limits (message and body sizes) are each edge's.
//
// Who may call it: core/generation_request.h (for both edges), the fuzzers
// and tests. Stateless; thread-safe.
#ifndef MUGL_SERVER_CORE_REQUEST_VALIDATION_H_
#define MUGL_SERVER_CORE_REQUEST_VALIDATION_H_

#include <cstdint>
#include <string>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"
#include "server/batching/generation_job.h"
#include "server/models/loaded_model.h"

namespace mugl::server {

struct RequestLimits {
  int max_count = 256;             // GenerateRequest.count in [1, max_count]
  int max_class_name_bytes = 256;  // longer names are refused unread
  // GenerateTimeline: segments per request, and their total duration.
  int max_timeline_segments = 16;
  double max_timeline_seconds = 120;
};

// InvalidArgument whose message starts with the offending field
// ("class_name: ...", "count: ...", "viewpoint: ...", "frame: ..."). For an
// unknown class name the message lists the closest known names. `pick_seed`
// is called (once) only when the request's seed is 0, and must not return 0.
absl::StatusOr<GenerationRequest> ValidateGenerateRequest(
    const v1::GenerateRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed);

// The class a request's `oneof action` names (class_id when has_id, else
// class_name when has_name), checked as ValidateGenerateRequest does; the
// message's field names start with `field_prefix` ("" for Generate,
// "segments[2]." for a timeline segment).
absl::StatusOr<int> ResolveRequestClass(bool has_id, int32_t class_id,
                                        bool has_name,
                                        const std::string& class_name,
                                        const LoadedModel& model,
                                        const RequestLimits& limits,
                                        absl::string_view field_prefix);

// viewpoint, frame, upsample and include_rotations as ValidateGenerateRequest
// checks and converts them (InvalidArgument "viewpoint: ..." / "frame: ...").
absl::Status ValidateOutputFields(int32_t viewpoint, v1::CoordinateFrame frame,
                                  bool upsample, bool include_rotations,
                                  const LoadedModel& model, int* viewpoint_out,
                                  OutputOptions* options_out);

// A random non-zero seed (from a thread-safe process-wide generator).
uint64_t PickRandomSeed();

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_REQUEST_VALIDATION_H_
