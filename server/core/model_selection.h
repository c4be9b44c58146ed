// Turns a request's model selectors (the `model` and `model_version` fields
// of GenerateRequest, ListActionsRequest, GetModelInfoRequest, and the same
// HTTP query parameters) into the model version that serves it, the same way
// for every method and protocol.
//
// Who may call it: the gRPC and HTTP services, PrepareGeneration, the admin
// service. Stateless; thread-safe.
#ifndef MUGL_SERVER_CORE_MODEL_SELECTION_H_
#define MUGL_SERVER_CORE_MODEL_SELECTION_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/models/loaded_model.h"
#include "server/models/model_registry.h"

namespace mugl::server {

// INVALID_ARGUMENT if a selector is longer than 128 bytes; else
// ModelRegistry::Resolve (UNAVAILABLE while nothing is loaded, NOT_FOUND
// naming the field and what is available).
absl::StatusOr<std::shared_ptr<const LoadedModel>> SelectModel(
    const ModelRegistry& registry, absl::string_view model,
    absl::string_view version_selector);

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_MODEL_SELECTION_H_
