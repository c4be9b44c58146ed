// The MotionGenerator gRPC service (callback API): the gRPC edge of the
// core's calls. Generate hands each call to a GenerateReactor (the gRPC
// transport of a core/generate_call.h GenerateCall); ListActions,
// GetModelInfo and ListModels answer at once through core/unary_calls.h.
// It only translates: request messages in, statuses out (status_util.h).
//
// Who may call it: gRPC (registered by the server). Thread-safe; holds no
// state of its own beyond its dependencies.
#ifndef MUGL_SERVER_GRPC_MOTION_SERVICE_H_
#define MUGL_SERVER_GRPC_MOTION_SERVICE_H_

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.grpc.pb.h"
#include "server/core/serving_dependencies.h"
#include "server/core/unary_calls.h"

namespace mugl::server {

class MotionService final : public v1::MotionGenerator::CallbackService {
 public:
  explicit MotionService(const ServingDependencies& deps)
      : deps_(deps), unary_(deps) {}

  grpc::ServerWriteReactor<v1::Motion>* Generate(
      grpc::CallbackServerContext* context,
      const v1::GenerateRequest* request) override;
  // Hands the call to a TimelineReactor (grpc/timeline_reactor.h).
  grpc::ServerWriteReactor<v1::TimelinePart>* GenerateTimeline(
      grpc::CallbackServerContext* context,
      const v1::GenerateTimelineRequest* request) override;
  grpc::ServerUnaryReactor* ListActions(
      grpc::CallbackServerContext* context,
      const v1::ListActionsRequest* request,
      v1::ListActionsResponse* response) override;
  grpc::ServerUnaryReactor* GetModelInfo(grpc::CallbackServerContext* context,
                                         const v1::GetModelInfoRequest* request,
                                         v1::ModelInfo* response) override;
  grpc::ServerUnaryReactor* ListModels(
      grpc::CallbackServerContext* context,
      const v1::ListModelsRequest* request,
      v1::ListModelsResponse* response) override;

 private:
  grpc::ServerUnaryReactor* FinishUnary(grpc::CallbackServerContext* context,
                                        absl::string_view method,
                                        absl::Time started,
                                        const absl::Status& status);

  const ServingDependencies deps_;
  const UnaryCalls unary_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_MOTION_SERVICE_H_
