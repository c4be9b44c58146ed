// Checks a GenerateRequest against the pinned model and the server's request
// limits, and resolves it into what the scheduler needs. The one place where
// the per-request limits (--max_count and the field ranges) are enforced.
//
// Who may call it: the motion service. Stateless; thread-safe.
#ifndef MUGL_SERVER_REQUEST_VALIDATION_H_
#define MUGL_SERVER_REQUEST_VALIDATION_H_

#include <cstdint>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"
#include "server/loaded_model.h"

namespace mugl::server {

struct RequestLimits {
  int max_count = 256;             // GenerateRequest.count in [1, max_count]
  int max_class_name_bytes = 256;  // longer names are refused unread
};

// A request that passed validation.
struct ValidatedGenerateRequest {
  int class_id = 0;
  int count = 0;
  uint64_t seed = 0;  // never 0: a request's 0 is replaced by a picked seed
  int viewpoint = 0;
  OutputOptions options;
};

// InvalidArgument whose message starts with the offending field
// ("class_name: ...", "count: ...", "viewpoint: ...", "frame: ..."). For an
// unknown class name the message lists the closest known names. `pick_seed`
// is called (once) only when the request's seed is 0, and must not return 0.
absl::StatusOr<ValidatedGenerateRequest> ValidateGenerateRequest(
    const v1::GenerateRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed);

// A random non-zero seed (from a thread-safe process-wide generator).
uint64_t PickRandomSeed();

}  // namespace mugl::server

#endif  // MUGL_SERVER_REQUEST_VALIDATION_H_
