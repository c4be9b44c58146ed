#include "server/http/http_motion_framing.h"

#include <google/protobuf/io/coded_stream.h>

#include <algorithm>
#include <cstdint>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "server/http/http_json.h"
#include "server/http/http_status.h"

namespace mugl::server {
namespace {

constexpr absl::string_view kNdjson = "application/x-ndjson";
constexpr absl::string_view kEventStream = "text/event-stream";
constexpr absl::string_view kProtobuf = "application/x-protobuf";

void AppendVarint(uint64_t value, std::string* out) {
  uint8_t bytes[10];
  uint8_t* end = google::protobuf::io::CodedOutputStream::WriteVarint64ToArray(
      value, bytes);
  out->append(reinterpret_cast<const char*>(bytes), end - bytes);
}

}  // namespace

MotionFraming MotionFramingForAccept(absl::string_view accept) {
  const std::string lower = absl::AsciiStrToLower(accept);
  struct Candidate {
    absl::string_view type;
    MotionFraming framing;
  };
  const Candidate candidates[] = {
      {kNdjson, MotionFraming::kNdjson},
      {kEventStream, MotionFraming::kServerSentEvents},
      {kProtobuf, MotionFraming::kProtobuf}};
  size_t best = std::string::npos;
  MotionFraming framing = MotionFraming::kNdjson;
  for (const Candidate& candidate : candidates) {
    const size_t at = absl::string_view(lower).find(candidate.type);
    if (at < best) {
      best = at;
      framing = candidate.framing;
    }
  }
  return framing;
}

absl::string_view MotionFramingContentType(MotionFraming framing) {
  switch (framing) {
    case MotionFraming::kServerSentEvents:
      return kEventStream;
    case MotionFraming::kProtobuf:
      return kProtobuf;
    case MotionFraming::kNdjson:
    default:
      return kNdjson;
  }
}

absl::Status AppendMotionFrame(MotionFraming framing, const v1::Motion& motion,
                               std::string* out) {
  if (framing == MotionFraming::kProtobuf) {
    const size_t size = motion.ByteSizeLong();
    AppendVarint(size, out);
    const size_t at = out->size();
    out->resize(at + size);
    if (!motion.SerializeToArray(out->data() + at, static_cast<int>(size))) {
      return absl::InternalError("cannot serialize a motion");
    }
    return absl::OkStatus();
  }
  // Printed straight into `out`: no copy of the text.
  const size_t start = out->size();
  const bool sse = framing == MotionFraming::kServerSentEvents;
  if (sse) out->append("event: motion\ndata: ");
  if (absl::Status status = AppendMotionJson(motion, out); !status.ok()) {
    out->resize(start);
    return status;
  }
  out->append(sse ? "\n\n" : "\n");
  return absl::OkStatus();
}

void AppendErrorFrame(MotionFraming framing, const absl::Status& error,
                      std::string* out) {
  const std::string object = ErrorObjectJson(error);
  switch (framing) {
    case MotionFraming::kServerSentEvents:
      absl::StrAppend(out, "event: error\ndata: ", object, "\n\n");
      return;
    case MotionFraming::kProtobuf:
      AppendVarint(0, out);
      absl::StrAppend(out, object);
      return;
    case MotionFraming::kNdjson:
      absl::StrAppend(out, "{\"error\":", object, "}\n");
      return;
  }
}

void AppendEndFrame(MotionFraming framing, std::string* out) {
  if (framing == MotionFraming::kServerSentEvents) {
    absl::StrAppend(out, "event: end\ndata: {}\n\n");
  }
}

}  // namespace mugl::server
