#include "server/http/http_status.h"

#include <nlohmann/json.hpp>

#include "server/core/call_record.h"

namespace mugl::server {

std::string ErrorObjectJson(absl::StatusCode code, absl::string_view message) {
  nlohmann::json error = {{"code", std::string(StatusCodeName(code))},
                          {"message", std::string(message)}};
  return error.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

int RetryAfterSeconds(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kResourceExhausted:
    case absl::StatusCode::kUnavailable:
      return 1;
    default:
      return 0;
  }
}

}  // namespace mugl::server
