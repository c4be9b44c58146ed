// One attempt of a load-run request over HTTP/1.1: POST /v1/motions:generate
// (docs/http.md) on a keep-alive cpp-httplib client, the chunked response
// split into motions as it arrives and each recorded in the request's
// RequestRecord, the outcome returned as the grpc::Status a gRPC call would
// have ended with (the code the server's error object names).
//
// Verification stays cheap, since the load generator shares the server's
// cores: an NDJSON line is checked to start {"index":"<i>","classId":<c>,
// and end with "}", and its seed, model version, model and integer version
// are read from its tail;
// no line is parsed as JSON (an {"error": ...} line is). A protobuf frame is
// parsed as a Motion, as the gRPC transport does.
//
// Who may call it: HttpTransport's workers. Blocking; `client` must not be
// used by another thread meanwhile.
#ifndef MUGL_CLIENT_LOADGEN_HTTP_CALL_H_
#define MUGL_CLIENT_LOADGEN_HTTP_CALL_H_

#include <grpcpp/support/status.h>
#include <httplib.h>

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "client/loadgen/request_record.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::loadgen {

// How the response frames its motions (the request's Accept header).
enum class HttpFraming { kNdjson, kProtobuf };

// The request body: `request` printed by protobuf's JSON printer, as the
// server reads it (lowerCamel names, the 64-bit seed as a string, enums by
// name); fields at their default are left out ("model" and "modelVersion"
// only when set), which the server reads as the default. Every field of the
// message is sent, including ones added later. InvalidArgument if the JSON
// would not say what `request` says (a string field that is not UTF-8).
absl::StatusOr<std::string> GenerateRequestJson(
    const v1::GenerateRequest& request);

// The gRPC code an HTTP error response stands for: the `code` of its JSON
// error object when it has one, else one that matches `http_status`.
grpc::StatusCode CodeOfHttpError(int http_status, absl::string_view body,
                                 std::string* message);

// Runs one attempt on `client`; `record` has BeginAttempt called.
grpc::Status RunHttpAttempt(httplib::Client& client, HttpFraming framing,
                            const v1::GenerateRequest& request,
                            absl::Duration deadline, RequestRecord* record);

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_HTTP_CALL_H_
