#include "client/loadgen/http_call.h"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "client/loadgen/load_options.h"
#include "motion/http_status_codes.h"

namespace mugl::loadgen {
namespace {

constexpr size_t kMaxErrorBody = 64 * 1024;
// The fields after the float arrays (frame, seed, viewpoint, upsampled,
// modelVersion) fit well within this many bytes at a line's end.
constexpr size_t kTailBytes = 512;

grpc::StatusCode GrpcCodeForHttpStatus(int http_status) {
  // absl's codes have gRPC's numbers.
  return static_cast<grpc::StatusCode>(CodeForHttpStatus(http_status));
}

// The status an {"code": ..., "message": ...} object stands for, if `text`
// is one.
std::optional<grpc::Status> StatusOfErrorObject(absl::string_view text) {
  nlohmann::json object = nlohmann::json::parse(text, nullptr, false);
  if (!object.is_object() || !object.contains("code") ||
      !object["code"].is_string()) {
    return std::nullopt;
  }
  absl::StatusOr<grpc::StatusCode> code =
      ParseRetryCode(object["code"].get<std::string>());
  if (!code.ok()) return std::nullopt;
  std::string message;
  if (object.contains("message") && object["message"].is_string()) {
    message = object["message"].get<std::string>();
  }
  return grpc::Status(*code, message);
}

// Reads the digits of an unsigned number at `text[*at]`, moving past them.
bool ConsumeNumber(absl::string_view text, size_t* at, uint64_t* value) {
  const size_t start = *at;
  while (*at < text.size() && text[*at] >= '0' && text[*at] <= '9') ++*at;
  return *at > start &&
         absl::SimpleAtoi(text.substr(start, *at - start), value);
}

bool ConsumeLiteral(absl::string_view text, size_t* at,
                    absl::string_view literal) {
  if (text.substr(*at, literal.size()) != literal) return false;
  *at += literal.size();
  return true;
}

// The "model" and "version" fields in `tail` (the part of a line after its
// modelVersion), each "" / 0 when absent (a server without model names);
// false if one is there but malformed.
bool ReadModelFields(absl::string_view tail, absl::string_view* model,
                     uint64_t* version) {
  constexpr absl::string_view kModel = "\"model\":\"";
  constexpr absl::string_view kVersion = "\"version\":\"";
  *model = absl::string_view();
  *version = 0;
  if (const size_t at = tail.find(kModel); at != absl::string_view::npos) {
    const size_t start = at + kModel.size();
    const size_t end = tail.find('"', start);
    if (end == absl::string_view::npos) return false;
    *model = tail.substr(start, end - start);
  }
  if (size_t at = tail.find(kVersion); at != absl::string_view::npos) {
    at += kVersion.size();
    return ConsumeNumber(tail, &at, version) && at < tail.size() &&
           tail[at] == '"';
  }
  return true;
}

// Splits a response body into motions as its chunks arrive and records
// them; remembers the error frame that ends a failed stream.
class MotionStreamReader {
 public:
  MotionStreamReader(HttpFraming framing, RequestRecord* record)
      : framing_(framing), record_(record) {}

  void Feed(const char* data, size_t size) {
    if (error_text_.has_value()) {
      error_text_->append(data, std::min(size, kMaxErrorBody));
      return;
    }
    buffer_.append(data, size);
    size_t consumed = 0;
    if (framing_ == HttpFraming::kNdjson) {
      size_t newline;
      while ((newline = buffer_.find('\n', consumed)) != std::string::npos) {
        OnLine(absl::string_view(buffer_).substr(consumed, newline - consumed));
        consumed = newline + 1;
        if (error_text_.has_value()) break;
      }
    } else {
      while (!error_text_.has_value()) {
        uint64_t length = 0;
        size_t at = consumed;
        if (!ReadVarint(&at, &length)) break;
        if (length == 0) {  // the error object follows, to the end
          error_text_ = buffer_.substr(at);
          consumed = buffer_.size();
          break;
        }
        if (buffer_.size() - at < length) break;
        if (motion_.ParseFromArray(buffer_.data() + at,
                                   static_cast<int>(length))) {
          record_->RecordMotion(motion_, absl::Now());
        } else {
          record_->RecordMotionFields(-1, 0, 0, "", "", 0, absl::Now());
        }
        consumed = at + length;
      }
    }
    buffer_.erase(0, consumed);
  }

  // The stream's outcome once the body is complete.
  grpc::Status Finish() {
    if (error_text_.has_value()) {
      // NDJSON: {"error": {...}}; protobuf: the object itself.
      absl::string_view text = *error_text_;
      std::optional<grpc::Status> status;
      if (framing_ == HttpFraming::kNdjson) {
        nlohmann::json line = nlohmann::json::parse(text, nullptr, false);
        if (line.is_object() && line.contains("error")) {
          status = StatusOfErrorObject(line["error"].dump());
        }
      } else {
        status = StatusOfErrorObject(text);
      }
      if (status.has_value()) return *status;
      return grpc::Status(
          grpc::StatusCode::INTERNAL,
          absl::StrCat("unreadable error frame: ", text.substr(0, 200)));
    }
    if (!buffer_.empty()) {  // a partial frame
      return grpc::Status(grpc::StatusCode::INTERNAL,
                          "the stream ended inside a motion frame");
    }
    return grpc::Status::OK;
  }

 private:
  void OnLine(absl::string_view line) {
    if (line.empty()) return;
    if (line.substr(0, 9) == "{\"error\":") {
      error_text_ = std::string(line);
      return;
    }
    // {"index":"<i>","classId":<c>, ... ,"seed":"<s>", ...
    // "modelVersion":"<v>"[,"model":"<m>","version":"<n>"]}
    size_t at = 0;
    uint64_t index = 0, class_id = 0, seed = 0, number = 0;
    absl::string_view version, model;
    const bool head_ok = ConsumeLiteral(line, &at, "{\"index\":\"") &&
                         ConsumeNumber(line, &at, &index) &&
                         ConsumeLiteral(line, &at, "\",\"classId\":") &&
                         ConsumeNumber(line, &at, &class_id) &&
                         line.back() == '}';
    bool tail_ok = false;
    if (head_ok) {
      const size_t tail_start =
          line.size() > kTailBytes ? line.size() - kTailBytes : 0;
      const absl::string_view tail = line.substr(tail_start);
      size_t seed_at = tail.rfind("\"seed\":\"");
      const size_t version_at = tail.rfind("\"modelVersion\":\"");
      if (seed_at != absl::string_view::npos &&
          version_at != absl::string_view::npos) {
        seed_at += 8;
        const size_t version_start = version_at + 16;
        const size_t version_end = tail.find('"', version_start);
        tail_ok = ConsumeNumber(tail, &seed_at, &seed) &&
                  version_end != absl::string_view::npos;
        if (tail_ok) {
          version = tail.substr(version_start, version_end - version_start);
          tail_ok = ReadModelFields(tail.substr(version_end), &model, &number);
        }
      }
    }
    if (!head_ok || !tail_ok) {
      record_->RecordMotionFields(-1, 0, 0, "", "", 0, absl::Now());
      return;
    }
    record_->RecordMotionFields(
        static_cast<int64_t>(index), static_cast<int32_t>(class_id), seed,
        version, model, static_cast<int64_t>(number), absl::Now());
  }

  // A varint at buffer_[*at]; false if it is not complete yet.
  bool ReadVarint(size_t* at, uint64_t* value) {
    uint64_t result = 0;
    for (int shift = 0; shift < 64 && *at < buffer_.size(); shift += 7) {
      const auto byte = static_cast<uint8_t>(buffer_[(*at)++]);
      result |= static_cast<uint64_t>(byte & 0x7f) << shift;
      if ((byte & 0x80) == 0) {
        *value = result;
        return true;
      }
    }
    return false;
  }

  const HttpFraming framing_;
  RequestRecord* const record_;
  std::string buffer_;  // the part of the body not split yet
  std::optional<std::string> error_text_;
  v1::Motion motion_;
};

}  // namespace

absl::StatusOr<std::string> GenerateRequestJson(
    const v1::GenerateRequest& request) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = false;  // defaults left out
  options.preserve_proto_field_names = false;     // lowerCamel, as served
  std::string body;
  const auto printed =
      google::protobuf::util::MessageToJsonString(request, &body, options);
  if (!printed.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cannot print the GenerateRequest as JSON: ",
        std::string(printed.message().data(), printed.message().size())));
  }
  // The printer drops the bytes of a string that are not UTF-8 (a
  // --model-versions selector can have them): refuse a body that says
  // something else than `request` rather than send it.
  v1::GenerateRequest read_back;
  if (!google::protobuf::util::JsonStringToMessage(body, &read_back).ok() ||
      !google::protobuf::util::MessageDifferencer::Equals(request, read_back)) {
    return absl::InvalidArgumentError(
        "the GenerateRequest does not print as JSON faithfully (a string "
        "field that is not UTF-8?)");
  }
  return body;
}

grpc::StatusCode CodeOfHttpError(int http_status, absl::string_view body,
                                 std::string* message) {
  if (std::optional<grpc::Status> status = StatusOfErrorObject(body);
      status.has_value() && !status->ok()) {
    *message = status->error_message();
    return status->error_code();
  }
  *message = absl::StrCat("HTTP ", http_status, ": ", body.substr(0, 200));
  return GrpcCodeForHttpStatus(http_status);
}

grpc::Status RunHttpAttempt(httplib::Client& client, HttpFraming framing,
                            const v1::GenerateRequest& request,
                            absl::Duration deadline, RequestRecord* record) {
  const absl::Time give_up = absl::Now() + deadline;
  // The server ends the stream at the deadline; the socket timeouts are a
  // second's margin behind it.
  const int64_t connect_us =
      std::min<int64_t>(absl::ToInt64Microseconds(deadline), 10'000'000);
  const int64_t socket_us = absl::ToInt64Microseconds(deadline) + 1'000'000;
  client.set_connection_timeout(connect_us / 1'000'000, connect_us % 1'000'000);
  client.set_read_timeout(socket_us / 1'000'000, socket_us % 1'000'000);
  client.set_write_timeout(socket_us / 1'000'000, socket_us % 1'000'000);

  MotionStreamReader reader(framing, record);
  int http_status = 0;
  std::string error_body;
  httplib::Request req;
  req.method = "POST";
  req.path = absl::StrCat("/v1/motions:generate?timeout=",
                          absl::ToInt64Microseconds(deadline), "us");
  req.headers = {
      {"Accept", framing == HttpFraming::kProtobuf ? "application/x-protobuf"
                                                   : "application/x-ndjson"},
      {"Accept-Encoding", "identity"}};
  absl::StatusOr<std::string> body = GenerateRequestJson(request);
  if (!body.ok()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        std::string(body.status().message()));
  }
  req.body = *std::move(body);
  req.set_header("Content-Type", "application/json");
  req.response_handler = [&http_status](const httplib::Response& response) {
    http_status = response.status;
    return true;
  };
  req.content_receiver = [&](const char* data, size_t size, uint64_t,
                             uint64_t) {
    if (http_status == 200) {
      reader.Feed(data, size);
    } else if (error_body.size() < kMaxErrorBody) {
      error_body.append(data,
                        std::min(size, kMaxErrorBody - error_body.size()));
    }
    return absl::Now() < give_up;
  };
  httplib::Response res;
  httplib::Error error = httplib::Error::Success;
  const bool sent = client.send(req, res, error);
  if (!sent) {
    if (absl::Now() >= give_up) {
      return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                          "deadline exceeded (client side)");
    }
    // The server went away or refused the connection: as gRPC's
    // UNAVAILABLE, so that retries treat it alike.
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        absl::StrCat("HTTP: ", httplib::to_string(error)));
  }
  if (res.status != 200) {
    if (error_body.empty()) error_body = res.body;
    std::string message;
    const grpc::StatusCode code =
        CodeOfHttpError(res.status, error_body, &message);
    return grpc::Status(code, message);
  }
  return reader.Finish();
}

}  // namespace mugl::loadgen
