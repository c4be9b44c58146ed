// One HTTP Generate call (POST /v1/motions:generate): the HTTP transport of
// a core/generate_call.h GenerateCall. The core owns the call's life
// (admission, validation, queueing, flow control, the state machine, the
// scheduler's deadline, metrics); this only translates. Nothing is sent
// until the first motion, so a refusal or a failure before it is an HTTP
// status with the JSON error object; from the first motion on, a chunked
// body of frames (http_motion_framing.h), one chunk in flight, the next
// written when the last is done; a failure after it is the framing's error
// frame. A client that closes its connection cancels the call; a stalled
// reader (the scheduler's stall timeout) has its connection closed.
//
// Who may call it: the HTTP API's generate route. Thread-safe: the call
// serialises its requests; the object keeps itself alive until the call is
// Done.
#ifndef MUGL_SERVER_HTTP_HTTP_GENERATE_STREAM_H_
#define MUGL_SERVER_HTTP_HTTP_GENERATE_STREAM_H_

#include <memory>
#include <string>

#include "mugl/v1/motion.pb.h"
#include "server/core/generate_call.h"
#include "server/core/serving_dependencies.h"
#include "server/http/http_motion_framing.h"
#include "server/http/http_request.h"
#include "server/http/http_server.h"

namespace mugl::server {

class HttpGenerateStream final
    : public CallTransport,
      public std::enable_shared_from_this<HttpGenerateStream> {
 public:
  // Starts the call; the exchange is answered by it.
  static void Start(const ServingDependencies& deps,
                    std::shared_ptr<HttpExchange> exchange,
                    const HttpGenerateRequest& request);

  // CallTransport.
  bool StartWrite(const GenerateCall& call, const Motion& motion,
                  bool last) override;
  void Finish(const GenerateCall& call, const absl::Status& status) override;
  void Cancel() override;
  std::string peer() const override;

  // Use Start.
  HttpGenerateStream(const ServingDependencies& deps,
                     std::shared_ptr<HttpExchange> exchange);

 private:
  // The call is over for this side: tells the call, lets go of itself.
  void Done();

  const std::shared_ptr<HttpExchange> exchange_;
  const MotionFraming framing_;
  std::shared_ptr<GenerateCall> call_;
  std::shared_ptr<HttpGenerateStream> self_;  // until Done
  // Touched by the one writer at a time (one write in flight).
  bool head_started_ = false;
  v1::Motion message_;
  std::string frame_;  // the chunk in flight, borrowed by the exchange
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_GENERATE_STREAM_H_
