#include "client/cli/model_selector.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "client/cli/command_failure.h"

namespace mugl::client {

std::string DescribeSelector(const ModelSelector& selector) {
  const std::string model =
      selector.model.empty() ? "the server's default model"
                             : absl::StrCat("model \"", selector.model, "\"");
  if (selector.version.empty()) {
    return selector.model.empty()
               ? model
               : absl::StrCat("the default version of ", model);
  }
  return absl::StrCat(model, " version \"", selector.version, "\"");
}

absl::Status ModelCallFailure(absl::string_view call, absl::string_view target,
                              const ModelSelector& selector,
                              const grpc::Status& status) {
  if (status.error_code() != grpc::StatusCode::NOT_FOUND) {
    return CallFailure(call, target, status);
  }
  std::string message = absl::StrCat(
      "the server at ", target, " does not serve ", DescribeSelector(selector));
  if (!status.error_message().empty()) {
    absl::StrAppend(&message, ": ", status.error_message());
  }
  absl::StrAppend(&message, " (mugl-client models lists what it serves)");
  return WithExitCode(absl::NotFoundError(message),
                      ExitCodeFor(grpc::StatusCode::NOT_FOUND));
}

}  // namespace mugl::client
