// One HTTP Generate call's side of the scheduler: admits the call, queues its
// motions (flow-controlled, like a gRPC call) and hands them, in index order,
// to the HTTP handler thread that writes them, which blocks in Next until the
// next motion, the end, a failure or the call's deadline. The handler reports
// each motion it wrote (Consumed), so the scheduler stays at most a window
// ahead of the reader, and Closes the stream when the response is over or the
// client is gone, which drops whatever work is left.
//
//   Start -> Next ... (motion, Consumed)* ... -> end or failure -> Close
//
// Who may call it: the HTTP API (http_api.cc), on the connection's thread.
// Thread-safe: the scheduler's deliveries arrive on its thread; Next,
// Consumed and Close are for one handler thread at a time.
#ifndef MUGL_SERVER_HTTP_MOTION_STREAM_H_
#define MUGL_SERVER_HTTP_MOTION_STREAM_H_

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"
#include "server/generate_reactor.h"
#include "server/generation_job.h"
#include "server/loaded_model.h"
#include "server/request_validation.h"

namespace mugl::server {

class HttpMotionStream final
    : public MotionSink,
      public std::enable_shared_from_this<HttpMotionStream> {
 public:
  // The admitted, queued stream, or why the request is refused: UNAVAILABLE
  // (draining, no model), INVALID_ARGUMENT, RESOURCE_EXHAUSTED (queue full).
  // A refused call is recorded in the metrics here, as `method` (Generate,
  // Export) of protocol http.
  static absl::StatusOr<std::shared_ptr<HttpMotionStream>> Start(
      const GenerateDependencies& deps, const v1::GenerateRequest& request,
      absl::Time deadline, absl::string_view method = "Generate");

  // Use Start.
  HttpMotionStream(const GenerateDependencies& deps, absl::string_view method,
                   absl::Time started_at);
  ~HttpMotionStream() override;

  struct Event {
    enum class Kind { kMotion, kEnd, kFailure };
    Kind kind = Kind::kEnd;
    Motion motion;        // kMotion
    bool last = false;    // kMotion: the request's last motion
    absl::Status status;  // kFailure
  };
  // Blocks until the next motion, the end (after the last motion was
  // returned) or a failure: the model failed (INTERNAL), the scheduler
  // stopped (UNAVAILABLE), the reader stalled (RESOURCE_EXHAUSTED) or the
  // deadline passed (DEADLINE_EXCEEDED, and the work is dropped).
  Event Next();
  // One motion returned by Next was written to the client.
  void Consumed();
  // The response is over with `code` (the gRPC code it stands for; OK when
  // every motion was written): drops the work left, releases the admission
  // and records the call. Later calls do nothing.
  void Close(absl::StatusCode code);

  const LoadedModel& model() const { return *model_; }
  const ValidatedGenerateRequest& request() const { return request_; }

  // MotionSink (the scheduler's delivery thread).
  void OnMotions(std::vector<Motion> motions) override;
  void OnGenerationFailed(const absl::Status& status) override;
  void OnStalled(const absl::Status& status) override;

 private:
  // Written by Start before another thread sees the stream.
  const GenerateDependencies deps_;
  const std::string method_;
  const absl::Time started_at_;
  absl::Time deadline_ = absl::InfiniteFuture();
  std::shared_ptr<const LoadedModel> model_;
  ValidatedGenerateRequest request_;
  bool first_motion_sent_ = false;  // handler thread only
  int returned_ = 0;                // motions Next returned; handler only

  absl::Mutex mu_;
  std::optional<JobId> job_ ABSL_GUARDED_BY(mu_);
  std::deque<Motion> ready_ ABSL_GUARDED_BY(mu_);
  std::optional<absl::Status> failure_ ABSL_GUARDED_BY(mu_);
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_MOTION_STREAM_H_
