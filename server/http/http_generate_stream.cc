#include "server/http/http_generate_stream.h"

#include <utility>

#include "server/core/proto_conversion.h"
#include "server/ops/metrics.h"

namespace mugl::server {

void HttpGenerateStream::Start(const ServingDependencies& deps,
                               std::shared_ptr<HttpExchange> exchange,
                               const HttpGenerateRequest& request) {
  auto stream = std::make_shared<HttpGenerateStream>(deps, std::move(exchange));
  stream->self_ = stream;
  if (request.deadline != absl::InfiniteFuture()) {
    // The scheduler drops work still queued at the deadline; this ends the
    // call at it also while a batch runs or motions wait for the reader.
    std::weak_ptr<HttpGenerateStream> weak = stream;
    stream->exchange_->OnDeadline(request.deadline, [weak] {
      if (auto me = weak.lock()) me->call_->DeadlinePassed();
    });
  }
  stream->call_->Start(request.request, request.deadline);
}

HttpGenerateStream::HttpGenerateStream(const ServingDependencies& deps,
                                       std::shared_ptr<HttpExchange> exchange)
    : exchange_(std::move(exchange)),
      framing_(MotionFramingForAccept(exchange_->request().header("Accept"))),
      call_(GenerateCall::Create(deps, kHttpProtocol, "Generate", this)) {}

bool HttpGenerateStream::StartWrite(const GenerateCall& call,
                                    const Motion& motion, bool last) {
  const GenerationRequest& request = call.request();
  MotionToProto(motion, call.model(), request.viewpoint, request.options,
                &message_);
  frame_.clear();  // keeps its capacity: no allocation per motion
  absl::Status printed = AppendMotionFrame(framing_, message_, &frame_);
  if (!head_started_) {
    HttpResponse head;
    head.status = 200;
    head.content_type = std::string(MotionFramingContentType(framing_));
    head.set_header("Cache-Control", "no-store");
    head.set_header("X-Content-Type-Options", "nosniff");
    exchange_->StartStream(std::move(head));
    std::weak_ptr<HttpGenerateStream> weak = self_;
    exchange_->OnClientGone([weak] {
      if (auto me = weak.lock()) {
        me->call_->ClientCancelled(absl::StatusCode::kCancelled);
      }
    });
    head_started_ = true;
  }
  auto me = shared_from_this();
  if (!printed.ok()) {
    // Never for the public messages; the stream ends with the error frame,
    // and the call as if the client had left.
    frame_.clear();
    AppendErrorFrame(framing_, printed, &frame_);
    exchange_->WriteBorrowedChunk(frame_, true, [me, last](bool) {
      if (last) {
        me->Done();
      } else {
        me->call_->WriteDone(false);
      }
    });
    return false;
  }
  if (last) AppendEndFrame(framing_, &frame_);
  exchange_->WriteBorrowedChunk(frame_, last, [me, last](bool ok) {
    if (last) {
      me->Done();
    } else {
      me->call_->WriteDone(ok);
    }
  });
  return false;
}

void HttpGenerateStream::Finish(const GenerateCall&,
                                const absl::Status& status) {
  if (!head_started_) {
    exchange_->Respond(HttpErrorResponse(status));
    Done();
    return;
  }
  if (status.code() == absl::StatusCode::kCancelled ||
      status.code() == absl::StatusCode::kResourceExhausted) {
    // The client is gone, or stopped reading: it would read no error frame.
    exchange_->Abort();
    Done();
    return;
  }
  frame_.clear();
  AppendErrorFrame(framing_, status, &frame_);
  auto me = shared_from_this();
  exchange_->WriteBorrowedChunk(frame_, true, [me](bool) { me->Done(); });
}

void HttpGenerateStream::Cancel() { exchange_->Abort(); }

std::string HttpGenerateStream::peer() const {
  return exchange_->request().peer;
}

void HttpGenerateStream::Done() {
  call_->Done();
  self_.reset();
}

}  // namespace mugl::server
