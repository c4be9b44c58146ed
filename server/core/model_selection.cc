#include "server/core/model_selection.h"

#include "absl/strings/str_cat.h"
#include "motion/model_repository_layout.h"

namespace mugl::server {

absl::StatusOr<std::shared_ptr<const LoadedModel>> SelectModel(
    const ModelRegistry& registry, absl::string_view model,
    absl::string_view version_selector) {
  if (model.size() > kMaxModelNameBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model: ", model.size(), " bytes, more than ", kMaxModelNameBytes));
  }
  if (version_selector.size() > kMaxModelNameBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("model_version: ", version_selector.size(),
                     " bytes, more than ", kMaxModelNameBytes));
  }
  return registry.Resolve(model, version_selector);
}

}  // namespace mugl::server
