// One attempt of a load-run request: a Generate call on gRPC's callback API
// (ClientReadReactor), so that hundreds of concurrent streams need no thread
// each. Every motion read is recorded in the request's RequestRecord; when
// the call ends, `done` runs with its status.
//
// Who may call it: the load runner (Start). The object deletes itself just
// before `done` runs. Its callbacks run on gRPC's threads, one at a time.
#ifndef MUGL_CLIENT_LOADGEN_GENERATE_CALL_H_
#define MUGL_CLIENT_LOADGEN_GENERATE_CALL_H_

#include <grpcpp/grpcpp.h>

#include <functional>

#include "absl/time/time.h"
#include "client/loadgen/request_record.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::loadgen {

class GenerateCall final : public grpc::ClientReadReactor<v1::Motion> {
 public:
  using DoneCallback =
      std::function<void(RequestRecord* record, const grpc::Status& status)>;

  // Starts the call; `record` must outlive it and have BeginAttempt called.
  static void Start(v1::MotionGenerator::Stub* stub,
                    const v1::GenerateRequest& request, absl::Duration deadline,
                    RequestRecord* record, DoneCallback done);

  void OnReadDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

 private:
  GenerateCall(const v1::GenerateRequest& request, RequestRecord* record,
               DoneCallback done);

  RequestRecord* const record_;
  DoneCallback done_;  // moved out in OnDone
  grpc::ClientContext context_;
  const v1::GenerateRequest request_;  // alive until the call ends
  v1::Motion message_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_GENERATE_CALL_H_
