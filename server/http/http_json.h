// The HTTP API's JSON: protobuf's own JSON mapping (google/protobuf/util/
// json_util.h) for the public messages, so HTTP bodies are exactly the gRPC
// messages: requests accept lowerCamel and proto field names and refuse
// unknown fields; responses print lowerCamel names with every primitive
// field present (a motion's "index": "0" is not left out), 64-bit integers
// as strings and enums by name, as the mapping says.
//
// Who may call it: the HTTP API, its tests and the JSON fuzz target.
// Stateless; thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_JSON_H_
#define MUGL_SERVER_HTTP_HTTP_JSON_H_

#include <google/protobuf/message.h>

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::server {

// Parses a request body into `message` (cleared first). InvalidArgument
// with the parser's reason ("body: ...") for malformed JSON, unknown fields,
// wrong types or out-of-range numbers.
absl::Status ParseJsonBody(absl::string_view body,
                           google::protobuf::Message* message);

// `message` as one line of JSON (no newline at the end). Internal if the
// printer fails (it does not for the public messages).
absl::Status PrintJson(const google::protobuf::Message& message,
                       std::string* out);

// The same JSON as PrintJson(motion) would give, up to how each float is
// spelled: the float arrays (joints, trajectory, rotations) are written with
// std::to_chars (the shortest text that reads back as the same float),
// about ten times faster than protobuf's printer, which still prints every
// other field. Parsing either text gives the same message, float for float
// (tests/server/http_json_test.cc).
absl::Status PrintMotionJson(const v1::Motion& motion, std::string* out);
// PrintMotionJson's text appended to `out` (which keeps what it holds).
absl::Status AppendMotionJson(const v1::Motion& motion, std::string* out);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_JSON_H_
