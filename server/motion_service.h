// The MotionGenerator gRPC service (callback API): Generate hands each call
// to a GenerateReactor; ListActions and GetModelInfo answer from the model
// version the request selects, ListModels from the registry, at once. Every
// method returns UNAVAILABLE while the server is draining, and all but
// ListModels while no model is loaded.
//
// Who may call it: gRPC (registered by the server). Thread-safe; holds no
// state of its own beyond its dependencies.
#ifndef MUGL_SERVER_MOTION_SERVICE_H_
#define MUGL_SERVER_MOTION_SERVICE_H_

#include <grpcpp/grpcpp.h>

#include "mugl/v1/motion.grpc.pb.h"
#include "server/generate_reactor.h"

namespace mugl::server {

class MotionService final : public v1::MotionGenerator::CallbackService {
 public:
  explicit MotionService(const GenerateDependencies& deps) : deps_(deps) {}

  grpc::ServerWriteReactor<v1::Motion>* Generate(
      grpc::CallbackServerContext* context,
      const v1::GenerateRequest* request) override;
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
  // The model version the selectors name (model_selection.h), or
  // UNAVAILABLE while draining.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> ServingModel(
      absl::string_view model, absl::string_view model_version) const;
  grpc::ServerUnaryReactor* FinishUnary(grpc::CallbackServerContext* context,
                                        absl::string_view method,
                                        absl::Time started,
                                        const absl::Status& status);

  const GenerateDependencies deps_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_MOTION_SERVICE_H_
