// A generation job as its caller describes it to the scheduler: what a
// validated request asks for (GenerationRequest), of which pinned model
// (GenerationJobSpec), and where the motions go (MotionSink). The batch
// scheduler (scheduler.h) takes these; its job queue (job_queue.h) keeps
// them.
//
// Who may call it: the call core (core/generation_request.h fills specs from
// requests, core/generate_call.h is the sink of both edges' calls) and
// tests; the scheduler and its job queue read specs and call sinks. Plain value
// types: thread-compatible. How and on which thread sink methods are called is
// said in scheduler.h.
#ifndef MUGL_SERVER_BATCHING_GENERATION_JOB_H_
#define MUGL_SERVER_BATCHING_GENERATION_JOB_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "motion/motion.h"
#include "server/models/loaded_model.h"

namespace mugl::server {

// Where a job's motions go.
class MotionSink {
 public:
  virtual ~MotionSink() = default;
  // The job's next motions, consecutive indices in increasing order (those
  // of one batch). The last call carries motion count - 1.
  virtual void OnMotions(std::vector<Motion> motions) = 0;
  // The job ended before all its motions were delivered: the model failed
  // (INTERNAL), its deadline passed while queued (DEADLINE_EXCEEDED) or the
  // scheduler stopped (UNAVAILABLE). Nothing is delivered after it.
  virtual void OnGenerationFailed(const absl::Status& status) = 0;
  // Flow-controlled jobs: the sink consumed nothing for the stall timeout
  // while motions waited for it; the job is forgotten (RESOURCE_EXHAUSTED
  // `status`) and nothing more is delivered. The sink should end its call.
  virtual void OnStalled(const absl::Status& status) {}
};

// What a validated request asks the model for: motions 0 .. count - 1 of
// (class, viewpoint, seed), with these output options. The one struct that
// carries a request's fields from validation (core/request_validation.h) to
// the batcher; the batcher makes one model/generator.h MotionSpec per motion
// from it.
struct GenerationRequest {
  int class_id = 0;
  int count = 0;      // count >= 1
  uint64_t seed = 0;  // never 0 once validated: a request's 0 is replaced
  int viewpoint = 0;
  OutputOptions options;
};

// Everything that determines a job's motions, and where they go.
struct GenerationJobSpec {
  std::shared_ptr<const LoadedModel> model;  // pinned; not null
  GenerationRequest request;
  // Work still queued at the deadline is dropped (OnGenerationFailed).
  absl::Time deadline = absl::InfiniteFuture();
  std::shared_ptr<MotionSink> sink;  // not null
  // Generation waits for the sink's Consumed calls (see scheduler.h); the
  // sink must call Cancel once it is done with the job. Otherwise delivered
  // motions count as consumed, and the scheduler forgets the job after its
  // last delivery.
  bool flow_controlled = false;
  // Jobs with the same non-zero group share one fair share of each batch
  // (job_queue.h TakeBatch): the candidate requests of one timeline. 0: the
  // job is its own group.
  uint64_t share_group = 0;
};

using JobId = uint64_t;

}  // namespace mugl::server

#endif  // MUGL_SERVER_BATCHING_GENERATION_JOB_H_
