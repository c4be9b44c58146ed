// How an HTTP Generate response frames its motions, chosen by the request's
// Accept header:
//   application/x-ndjson (the default): one Motion in protobuf JSON per line;
//       a failure after the first motion is a last line {"error": {...}}.
//   text/event-stream: Server-Sent Events, "event: motion" with the Motion's
//       JSON as data, then "event: end" (data {}) after the last one, or
//       "event: error" with the error object.
//   application/x-protobuf: each Motion as a varint length and its binary
//       protobuf bytes (as protobuf's writeDelimitedTo); a failure is a
//       zero length followed by the error object's JSON to the end of the
//       body (no motion is empty).
// The error object is http_status.h's {"code": "...", "message": "..."}.
//
// Who may call it: the HTTP API. Stateless; thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_MOTION_FRAMING_H_
#define MUGL_SERVER_HTTP_HTTP_MOTION_FRAMING_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::server {

enum class MotionFraming { kNdjson, kServerSentEvents, kProtobuf };

// The framing an Accept header asks for (the first of the three media types
// it names; NDJSON when it names none, e.g. "*/*" or no header).
MotionFraming MotionFramingForAccept(absl::string_view accept);

// The response's Content-Type.
absl::string_view MotionFramingContentType(MotionFraming framing);

// Appends `motion`'s frame to `out`. Internal if it cannot be printed.
absl::Status AppendMotionFrame(MotionFraming framing, const v1::Motion& motion,
                               std::string* out);

// Appends the frame that ends a stream with `error` (not OK).
void AppendErrorFrame(MotionFraming framing, const absl::Status& error,
                      std::string* out);

// Appends what follows the last motion of a complete stream (SSE's end
// event; nothing for the others).
void AppendEndFrame(MotionFraming framing, std::string* out);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_MOTION_FRAMING_H_
