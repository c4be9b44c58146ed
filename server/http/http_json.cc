#include "server/http/http_json.h"

#include <google/protobuf/util/json_util.h>

#include <charconv>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace mugl::server {

absl::Status ParseJsonBody(absl::string_view body,
                           google::protobuf::Message* message) {
  message->Clear();
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  options.case_insensitive_enum_parsing = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(body.data(), body.size()), message,
      options);
  if (!status.ok()) {
    message->Clear();
    return absl::InvalidArgumentError(absl::StrCat(
        "body: not a valid ", message->GetDescriptor()->name(), " in JSON: ",
        std::string(status.message().data(), status.message().size())));
  }
  return absl::OkStatus();
}

absl::Status PrintJson(const google::protobuf::Message& message,
                       std::string* out) {
  out->clear();
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  const auto status =
      google::protobuf::util::MessageToJsonString(message, out, options);
  if (!status.ok()) {
    return absl::InternalError(absl::StrCat(
        "cannot print ", message.GetDescriptor()->name(), " as JSON: ",
        std::string(status.message().data(), status.message().size())));
  }
  return absl::OkStatus();
}

namespace {

// Appends `values` as a JSON array of numbers; non-finite values as the
// strings protobuf's mapping uses ("NaN", "Infinity", "-Infinity"). Writes
// straight into `out`'s storage (sized for the longest text first): a float
// is at most 15 characters by std::to_chars ("-1.17549435e-38"), a
// non-finite one 11 with its quotes.
void AppendFloatArray(const google::protobuf::RepeatedField<float>& values,
                      std::string* out) {
  constexpr size_t kMaxPerValue = 16;  // the text and a comma
  const size_t start = out->size();
  out->resize(start + 2 + kMaxPerValue * static_cast<size_t>(values.size()));
  char* p = out->data() + start;
  char* const end = out->data() + out->size();
  auto put = [&p](absl::string_view text) {
    std::memcpy(p, text.data(), text.size());
    p += text.size();
  };
  *p++ = '[';
  for (int i = 0; i < values.size(); ++i) {
    if (i > 0) *p++ = ',';
    const float value = values[i];
    if (std::isnan(value)) {
      put("\"NaN\"");
    } else if (std::isinf(value)) {
      put(value > 0 ? "\"Infinity\"" : "\"-Infinity\"");
    } else if (value == 0.0f && std::signbit(value)) {
      // "-0" would read back as +0 (an integer), "-0.0" as -0.
      put("-0.0");
    } else {
      p = std::to_chars(p, end, value).ptr;
    }
  }
  *p++ = ']';
  out->resize(static_cast<size_t>(p - out->data()));
}

}  // namespace

absl::Status PrintMotionJson(const v1::Motion& motion, std::string* out) {
  out->clear();
  return AppendMotionJson(motion, out);
}

absl::Status AppendMotionJson(const v1::Motion& motion, std::string* out) {
  // Everything but the float arrays through protobuf's printer: their
  // fields print as empty arrays, filled in below. A key with its quotes,
  // colon and bracket cannot occur inside a JSON string (quotes there are
  // escaped), so the first match is the field.
  v1::Motion head;
  head.CopyFrom(motion);
  head.clear_joints();
  head.clear_trajectory();
  head.clear_rotations();
  std::string printed;
  if (absl::Status status = PrintJson(head, &printed); !status.ok()) {
    return status;
  }
  out->reserve(out->size() + printed.size() +
               16 * static_cast<size_t>(motion.joints_size() +
                                        motion.trajectory_size() +
                                        motion.rotations_size()) +
               8);
  struct Field {
    absl::string_view key;
    const google::protobuf::RepeatedField<float>* values;
  };
  const Field fields[] = {{"\"joints\":[]", &motion.joints()},
                          {"\"trajectory\":[]", &motion.trajectory()},
                          {"\"rotations\":[]", &motion.rotations()}};
  size_t from = 0;
  for (const Field& field : fields) {
    const size_t at = printed.find(field.key.data(), from, field.key.size());
    if (at == std::string::npos) {
      return absl::InternalError(
          absl::StrCat("cannot find ", field.key, " in a printed motion"));
    }
    const size_t open = at + field.key.size() - 2;  // the '['
    out->append(printed, from, open - from);
    AppendFloatArray(*field.values, out);
    from = open + 2;
  }
  out->append(printed, from, std::string::npos);
  return absl::OkStatus();
}

}  // namespace mugl::server
