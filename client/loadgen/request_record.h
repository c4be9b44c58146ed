// What happened to one request of a load run: its plan (seed, class, count),
// its attempts (targets and status codes), its timing, and which motion
// indices arrived, so the run can tell motions received from motions lost or
// duplicated, also across retries.
//
// Accounting of motions, per request:
//   unique       distinct valid indices received over all attempts
//   duplicated   an index received twice within one attempt (a server bug)
//   redelivered  an index a previous attempt had already delivered (the cost
//                of retrying a call cut mid-stream; not counted in unique)
//   invalid      a motion whose index, seed or class is not the request's,
//                or (HTTP) a frame that is not a readable motion
//   missing      count - unique
//
// And which model versions served it: the valid motions counted by
// Motion.version, and whether one attempt's motions carried more than one
// (Motion.model, Motion.version) (a server bug: a call is served by one
// version).
//
// Not synchronised: one attempt at a time writes it (its gRPC callbacks are
// serialised, and attempts follow each other through the runner's lock);
// the report reads it after the run.
#ifndef MUGL_CLIENT_LOADGEN_REQUEST_RECORD_H_
#define MUGL_CLIENT_LOADGEN_REQUEST_RECORD_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "client/loadgen/request_plan.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::loadgen {

struct RequestRecord {
  explicit RequestRecord(const PlannedRequest& planned, absl::Time scheduled);

  // A new attempt on target `target_index` begins.
  void BeginAttempt(int target_index);
  // One motion of the current attempt arrived at `now`.
  void RecordMotion(const v1::Motion& motion, absl::Time now);
  // The same from the fields a caller read without parsing a whole Motion
  // (the HTTP NDJSON reader: index, class, seed, model version, model and
  // integer version only).
  void RecordMotionFields(int64_t index, int32_t class_id, uint64_t seed,
                          absl::string_view model_version,
                          absl::string_view model, int64_t version,
                          absl::Time now);
  // The current attempt ended with `status`.
  void EndAttempt(const grpc::Status& status);
  // The request is over (no more attempts) at `now`.
  void Finish(absl::Time now);

  bool ok() const { return final_code == grpc::StatusCode::OK; }
  int64_t missing() const { return plan.count - unique; }
  // The indices no attempt delivered, increasing.
  std::vector<int64_t> MissingIndices() const;

  PlannedRequest plan;
  absl::Time scheduled;  // latency is measured from here
  std::optional<absl::Time> first_motion;
  absl::Time finished;

  std::vector<int> attempt_targets;  // target index per attempt
  std::vector<grpc::StatusCode> attempt_codes;
  grpc::StatusCode final_code = grpc::StatusCode::UNKNOWN;
  std::string final_message;
  std::string model_version;  // of the last motion received
  // The index into LoadOptions::model_versions of the selector this
  // request's GenerateRequest.model_version carries; -1 without one.
  int selector = -1;
  // Valid motions received (redelivered ones included) by Motion.version.
  std::map<int64_t, int64_t> motions_by_version;
  // An attempt's motions carried more than one (model, version).
  bool mixed_versions = false;

  int64_t unique = 0;
  int64_t duplicated = 0;
  int64_t redelivered = 0;
  int64_t invalid = 0;

 private:
  std::vector<uint8_t> received_;      // per index, over all attempts
  std::vector<uint8_t> this_attempt_;  // per index, current attempt
  // The (model, version) of the current attempt's first valid motion.
  std::optional<std::pair<std::string, int64_t>> attempt_served_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_REQUEST_RECORD_H_
