// The MotionGenerator methods that answer at once, written once for both
// edges: ListActions and GetModelInfo answer from the model version the
// request's selectors name (model_selection.h), ListModels from the
// registry, and readiness (HTTP's /readyz) says whether a version would
// serve. Every one is UNAVAILABLE while the server is draining, and all but
// ListModels while no model is loaded. The edges turn the status into their
// transport's (grpc/status_util.h, http/http_status.h) and record the call
// (call_record.h).
//
// Who may call it: the gRPC motion service and the HTTP API. Stateless beyond
// its dependencies; thread-safe.
#ifndef MUGL_SERVER_CORE_UNARY_CALLS_H_
#define MUGL_SERVER_CORE_UNARY_CALLS_H_

#include <memory>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/serving_dependencies.h"
#include "server/models/loaded_model.h"

namespace mugl::server {

class UnaryCalls {
 public:
  explicit UnaryCalls(const ServingDependencies& deps) : deps_(deps) {}

  absl::Status ListActions(const v1::ListActionsRequest& request,
                           v1::ListActionsResponse* response) const;
  absl::Status GetModelInfo(const v1::GetModelInfoRequest& request,
                            v1::ModelInfo* response) const;
  absl::Status ListModels(const v1::ListModelsRequest& request,
                          v1::ListModelsResponse* response) const;
  // OK when a Generate call with these selectors would be served now.
  absl::Status Ready(absl::string_view model,
                     absl::string_view version_selector) const;

 private:
  // The version the selectors name, or UNAVAILABLE while draining.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> ServingModel(
      absl::string_view model, absl::string_view version_selector) const;

  const ServingDependencies deps_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_UNARY_CALLS_H_
