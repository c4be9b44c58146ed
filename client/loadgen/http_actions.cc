#include "client/loadgen/http_actions.h"

#include <httplib.h>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "client/loadgen/http_call.h"

namespace mugl::loadgen {

absl::StatusOr<std::vector<std::string>> FetchActionNamesOverHttp(
    const std::string& target, const std::string& model,
    absl::Duration timeout) {
  httplib::Client client(absl::StrCat("http://", target));
  const int64_t us = absl::ToInt64Microseconds(timeout);
  client.set_connection_timeout(us / 1'000'000, us % 1'000'000);
  client.set_read_timeout(us / 1'000'000, us % 1'000'000);
  // The named model's default version, as ListActions over gRPC; no
  // parameter for the server's default model.
  httplib::Params params;
  if (!model.empty()) params.emplace("model", model);
  const std::string what = model.empty()
                               ? std::string("/v1/actions")
                               : absl::StrCat("/v1/actions?model=", model);
  httplib::Result result = client.Get("/v1/actions", params, {});
  if (!result) {
    return absl::UnavailableError(
        absl::StrCat("cannot reach http://", target, what, ": ",
                     httplib::to_string(result.error()),
                     " (is mugl-server running there with --http_address?)"));
  }
  if (result->status != 200) {
    std::string message;
    const grpc::StatusCode code =
        CodeOfHttpError(result->status, result->body, &message);
    return absl::Status(
        static_cast<absl::StatusCode>(code),
        absl::StrCat("GET ", what, " on ", target, ": ", message));
  }
  nlohmann::json body = nlohmann::json::parse(result->body, nullptr, false);
  if (!body.is_object() || !body.contains("actions") ||
      !body["actions"].is_array()) {
    return absl::InternalError(
        absl::StrCat("GET ", what, " on ", target, ": not a class list"));
  }
  std::vector<std::string> names;
  for (const nlohmann::json& action : body["actions"]) {
    names.push_back(action.value("name", std::string()));
  }
  return names;
}

}  // namespace mugl::loadgen
