#include "client/cli/model_info_text.h"

#include <google/protobuf/util/json_util.h>

#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace mugl::client {
namespace {

void Line(std::string* text, absl::string_view key, absl::string_view value) {
  absl::StrAppendFormat(text, "%-18s %s\n", key, value);
}

}  // namespace

std::string ModelInfoText(const v1::ModelInfo& info) {
  std::string text;
  Line(&text, "model_version", info.model_version());
  Line(&text, "content_sha256", info.content_sha256());
  const v1::Provenance& p = info.provenance();
  std::string provenance = p.kind();
  if (!p.source_file().empty()) {
    absl::StrAppend(&provenance, " from ", p.source_file());
  }
  if (!p.source_sha256().empty()) {
    absl::StrAppend(&provenance, " (sha256 ", p.source_sha256(), ")");
  }
  if (!p.created_utc().empty()) {
    absl::StrAppend(&provenance, ", created ", p.created_utc());
  }
  Line(&text, "provenance", provenance);
  if (!p.details_json().empty() && p.details_json() != "{}") {
    Line(&text, "details", p.details_json());
  }
  Line(&text, "checkpoint", info.checkpoint_path());
  Line(&text, "loaded", info.loaded_utc());
  const v1::ArchitectureSizes& s = info.sizes();
  Line(&text, "sizes",
       absl::StrFormat("%d classes, %d people, %d joints, %d frames, latent "
                       "%d, %d components",
                       s.num_classes(), s.num_people(), s.num_joints(),
                       s.num_frames(), s.latent_dim(), s.num_components()));
  Line(&text, "fps", absl::StrCat(info.fps()));
  Line(&text, "length_threshold", absl::StrCat(info.length_threshold()));
  Line(&text, "viewpoints", absl::StrCat(info.num_viewpoints()));
  Line(&text, "joints", absl::StrJoin(info.joint_names(), ", "));
  Line(&text, "actions",
       absl::StrCat(info.actions_size(), " (mugl-client actions lists them)"));
  return text;
}

std::string ActionsText(const v1::ListActionsResponse& actions) {
  std::string text = " id  people  ntu  name\n";
  for (const v1::Action& a : actions.actions()) {
    absl::StrAppendFormat(&text, "%3d  %6d  %3d  %s\n", a.id(), a.num_people(),
                          a.ntu_action(), a.name());
  }
  absl::StrAppend(&text, actions.actions_size(), " classes of model ",
                  actions.model_version(), "\n");
  return text;
}

std::string MessageJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options)
           .ok()) {
    return "{}\n";
  }
  if (json.empty() || json.back() != '\n') json.push_back('\n');
  return json;
}

}  // namespace mugl::client
