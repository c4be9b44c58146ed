// Which model version a mugl-client command talks to: --model NAME and
// --model-version SEL (empty: the server's default model / that model's
// default version; "3" pins version 3, "canary" the version the label
// names), put into the request fields GenerateRequest, ListActionsRequest,
// GetModelInfoRequest and LoadCheckpointRequest share; and a failed call's
// NOT_FOUND (no such model or version) in plain words.
//
// Who may call it: the client's commands. Pure; thread-safe.
#ifndef MUGL_CLIENT_CLI_MODEL_SELECTOR_H_
#define MUGL_CLIENT_CLI_MODEL_SELECTOR_H_

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace mugl::client {

struct ModelSelector {
  std::string model;    // --model
  std::string version;  // --model-version

  bool empty() const { return model.empty() && version.empty(); }
};

// Sets request->model and request->model_version from `selector`.
template <typename Request>
void ApplyModelSelector(const ModelSelector& selector, Request* request) {
  request->set_model(selector.model);
  request->set_model_version(selector.version);
}

// What `selector` asks for, in words: e.g. "model \"mugl\" version \"3\"",
// "the default version of model \"mugl\"", "the server's default model".
std::string DescribeSelector(const ModelSelector& selector);

// The failed `call` on `target` (as CallFailure); a NOT_FOUND says that the
// server does not serve what `selector` asks for, with the server's message
// (which lists what it does serve) and a pointer to `mugl-client models`.
// Exits 3 (NOT_FOUND, exit_code.h).
absl::Status ModelCallFailure(absl::string_view call, absl::string_view target,
                              const ModelSelector& selector,
                              const grpc::Status& status);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_MODEL_SELECTOR_H_
