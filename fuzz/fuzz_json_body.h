// What the JSON request fuzzers share: a fuzzed body parsed as the HTTP API
// parses one, and the one shape every refusal must have (INVALID_ARGUMENT
// with a message; anything else aborts, which libFuzzer reports).
//
// Who may call it: fuzz/json_request_fuzzer.cc,
// fuzz/timeline_request_fuzzer.cc. Stateless.
#ifndef MUGL_FUZZ_FUZZ_JSON_BODY_H_
#define MUGL_FUZZ_FUZZ_JSON_BODY_H_

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "google/protobuf/message.h"
#include "server/http/http_json.h"

namespace mugl::fuzz {

// Aborts unless `status` is a proper refusal.
inline void CheckRefusal(const absl::Status& status) {
  if (status.code() != absl::StatusCode::kInvalidArgument ||
      status.message().empty()) {
    std::abort();
  }
}

// The bytes as a request body into `message`: true if they parse; false
// (the refusal checked) if not.
inline bool ParseFuzzedJsonBody(const uint8_t* data, size_t size,
                                google::protobuf::Message* message) {
  const absl::string_view body(reinterpret_cast<const char*>(data), size);
  const absl::Status parsed = server::ParseJsonBody(body, message);
  if (!parsed.ok()) CheckRefusal(parsed);
  return parsed.ok();
}

}  // namespace mugl::fuzz

#endif  // MUGL_FUZZ_FUZZ_JSON_BODY_H_
