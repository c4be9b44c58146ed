#include "server/http/http_request.h"

#include <algorithm>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "motion/http_status_codes.h"
#include "server/http/http_json.h"
#include "server/http/http_status.h"

namespace mugl::server {
namespace {

constexpr absl::string_view kJson = "application/json";

// The deadline a request asks for: `timeout` in the query or a
// Request-Timeout header, as a duration ("2.5s", "300ms") or seconds ("2.5").
absl::StatusOr<absl::Time> DeadlineOf(const HttpRequest& req, absl::Time now) {
  std::string text;
  if (req.has_param("timeout")) {
    text = req.param("timeout");
  } else if (req.has_header("Request-Timeout")) {
    text = req.header("Request-Timeout");
  } else {
    return absl::InfiniteFuture();
  }
  absl::Duration timeout;
  double seconds = 0;
  if (absl::SimpleAtod(text, &seconds)) {
    timeout = absl::Seconds(seconds);
  } else if (!absl::ParseDuration(text, &timeout)) {
    return absl::InvalidArgumentError(
        absl::StrCat("timeout: \"", text,
                     "\" is not a duration (e.g. \"2.5s\", \"300ms\")"));
  }
  if (!(timeout > absl::ZeroDuration())) {
    return absl::InvalidArgumentError(
        absl::StrCat("timeout: \"", text, "\" must be positive"));
  }
  return now + timeout;
}

// A body must say it is JSON (a charset parameter is fine).
absl::Status CheckJsonContentType(const HttpRequest& req) {
  const std::string type = absl::AsciiStrToLower(req.header("Content-Type"));
  const absl::string_view media = absl::StripAsciiWhitespace(
      absl::string_view(type).substr(0, std::min(type.find(';'), type.size())));
  if (media != kJson) {
    return absl::InvalidArgumentError(
        absl::StrCat("Content-Type: the body must be application/json, not \"",
                     req.header("Content-Type"), "\""));
  }
  return absl::OkStatus();
}

}  // namespace

HttpResponse HttpErrorResponse(const absl::Status& status) {
  HttpResponse res;
  res.status = HttpStatusForCode(status.code());
  if (const int retry = RetryAfterSeconds(status.code()); retry > 0) {
    res.set_header("Retry-After", std::to_string(retry));
  }
  res.content_type = std::string(kJson);
  res.body = ErrorObjectJson(status);
  return res;
}

absl::Status ReadJsonRequest(const HttpRequest& req, absl::Time now,
                             google::protobuf::Message* message,
                             absl::Time* deadline,
                             HttpResponse* error_response) {
  if (absl::Status status = CheckJsonContentType(req); !status.ok()) {
    *error_response = HttpErrorResponse(status);
    error_response->status = 415;  // Unsupported Media Type, INVALID_ARGUMENT
    return status;
  }
  absl::StatusOr<absl::Time> parsed_deadline = DeadlineOf(req, now);
  absl::Status status = parsed_deadline.status();
  if (status.ok()) status = ParseJsonBody(req.body, message);
  if (!status.ok()) {
    *error_response = HttpErrorResponse(status);
    return status;
  }
  *deadline = *parsed_deadline;
  return absl::OkStatus();
}

absl::StatusOr<HttpGenerateRequest> ReadGenerateRequest(
    const HttpRequest& req, absl::Time now, HttpResponse* error_response) {
  HttpGenerateRequest parsed;
  absl::Status status = ReadJsonRequest(req, now, &parsed.request,
                                        &parsed.deadline, error_response);
  if (!status.ok()) return status;
  return parsed;
}

}  // namespace mugl::server
