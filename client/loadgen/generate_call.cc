#include "client/loadgen/generate_call.h"

#include <chrono>
#include <utility>

#include "absl/time/clock.h"

namespace mugl::loadgen {

GenerateCall::GenerateCall(const v1::GenerateRequest& request,
                           RequestRecord* record, DoneCallback done)
    : record_(record), done_(std::move(done)), request_(request) {}

void GenerateCall::Start(v1::MotionGenerator::Stub* stub,
                         const v1::GenerateRequest& request,
                         absl::Duration deadline, RequestRecord* record,
                         DoneCallback done) {
  auto* call = new GenerateCall(request, record, std::move(done));
  call->context_.set_deadline(absl::ToChronoTime(absl::Now() + deadline));
  stub->async()->Generate(&call->context_, &call->request_, call);
  call->StartRead(&call->message_);
  call->StartCall();
}

void GenerateCall::OnReadDone(bool ok) {
  if (!ok) return;  // the stream ended; OnDone follows
  record_->RecordMotion(message_, absl::Now());
  StartRead(&message_);
}

void GenerateCall::OnDone(const grpc::Status& status) {
  // The call (its ClientContext above all) is gone before `done` runs: the
  // last `done` of a run lets the runner and then the channels be destroyed,
  // which must not race with this object's destruction.
  RequestRecord* const record = record_;
  const DoneCallback done = std::move(done_);
  const grpc::Status final_status = status;
  delete this;
  done(record, final_status);
}

}  // namespace mugl::loadgen
