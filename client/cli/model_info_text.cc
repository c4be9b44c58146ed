#include "client/cli/model_info_text.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace mugl::client {
namespace {

void Line(std::string* text, absl::string_view key, absl::string_view value) {
  absl::StrAppendFormat(text, "%-18s %s\n", key, value);
}

// "AVAILABLE", "LOADING"... (the enum value's name without its prefix).
std::string VersionStateName(v1::ModelVersionState state) {
  constexpr absl::string_view kPrefix = "MODEL_VERSION_STATE_";
  std::string name = v1::ModelVersionState_Name(state);
  if (name.empty()) return absl::StrCat("STATE_", static_cast<int>(state));
  if (absl::StartsWith(name, kPrefix)) name.erase(0, kPrefix.size());
  return name;
}

}  // namespace

std::string ModelInfoText(const v1::ModelInfo& info) {
  std::string text;
  if (!info.model().empty()) {
    Line(&text, "model", info.model());
    Line(&text, "version", absl::StrCat(info.version()));
    Line(&text, "labels",
         info.labels().empty() ? "-" : absl::StrJoin(info.labels(), ", "));
  }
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
                  actions.model_version());
  if (!actions.model().empty()) {
    absl::StrAppend(&text, " (", actions.model(), " version ",
                    actions.version(), ")");
  }
  absl::StrAppend(&text, "\n");
  return text;
}

std::string ModelsText(const v1::ListModelsResponse& models) {
  struct Row {
    std::string model, version, state, labels, model_version, error;
  };
  std::vector<Row> rows = {
      {"model", "version", "state", "labels", "model_version", ""}};
  std::vector<std::string> pending;
  for (const v1::ModelStatus& model : models.models()) {
    const std::string name = model.name() == models.default_model()
                                 ? model.name() + "*"
                                 : model.name();
    for (const v1::ModelVersionStatus& version : model.versions()) {
      Row row;
      row.model = name;
      row.version =
          absl::StrCat(version.version(),
                       version.version() == model.default_version() ? "*" : "");
      row.state = VersionStateName(version.state());
      row.labels =
          version.labels().empty() ? "-" : absl::StrJoin(version.labels(), ",");
      row.model_version =
          version.model_version().empty() ? "-" : version.model_version();
      if (!version.error().empty()) {
        row.error = absl::StrCat("error: ", version.error());
      }
      rows.push_back(std::move(row));
    }
    if (model.versions().empty()) {
      rows.push_back({name, "-", "no versions", "-", "-", ""});
    }
    std::map<std::string, int64_t> sorted(model.pending_labels().begin(),
                                          model.pending_labels().end());
    for (const auto& [label, version] : sorted) {
      pending.push_back(absl::StrCat(model.name(), ": label \"", label,
                                     "\" will name version ", version,
                                     " once it is available"));
    }
  }
  int widths[5] = {0, 0, 0, 0, 0};
  for (const Row& row : rows) {
    const std::string* cells[5] = {&row.model, &row.version, &row.state,
                                   &row.labels, &row.model_version};
    for (int i = 0; i < 5; ++i) {
      widths[i] = std::max(widths[i], static_cast<int>(cells[i]->size()));
    }
  }
  std::string text;
  for (const Row& row : rows) {
    std::string line = absl::StrFormat(
        "%-*s  %-*s  %-*s  %-*s  %s", widths[0], row.model, widths[1],
        row.version, widths[2], row.state, widths[3], row.labels,
        row.error.empty() ? row.model_version
                          : absl::StrFormat("%-*s  %s", widths[4],
                                            row.model_version, row.error));
    absl::StrAppend(&text, absl::StripTrailingAsciiWhitespace(line), "\n");
  }
  if (models.models().empty()) absl::StrAppend(&text, "(no models)\n");
  for (const std::string& line : pending) absl::StrAppend(&text, line, "\n");
  absl::StrAppend(&text, "* = the default model",
                  models.default_model().empty() ? " (none: requests must "
                                                   "name a model)"
                                                 : "",
                  "; a model's default version (what a request without "
                  "--model-version gets)\n");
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
