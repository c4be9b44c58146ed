#include "server/models/model_registry.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "motion/motion.h"
#include "server/models/version_policy.h"
#include "server/ops/log.h"

namespace mugl::server {

absl::Status MapLoadError(const absl::Status& error, const std::string& path) {
  const std::string message =
      absl::StrCat("checkpoint \"", path, "\": ", error.message());
  switch (error.code()) {
    case absl::StatusCode::kInvalidArgument:
      return absl::InvalidArgumentError(message);
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kDataLoss:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kOutOfRange:
    default:
      return absl::FailedPreconditionError(message);
  }
}

ModelRegistry::ModelRegistry(ModelRegistryOptions options,
                             ServerMetrics* metrics)
    : options_(std::move(options)), metrics_(metrics) {}

std::string ModelRegistry::DefaultModelLocked() const {
  if (!options_.default_model.empty()) return options_.default_model;
  if (models_.size() == 1) return models_.begin()->first;
  return std::string();
}

int64_t ModelRegistry::DefaultVersionLocked(const ModelSlot& slot) {
  if (auto stable = slot.labels.find(kStableLabel);
      stable != slot.labels.end()) {
    return stable->second;
  }
  for (auto it = slot.versions.rbegin(); it != slot.versions.rend(); ++it) {
    if (it->second.state == VersionState::kAvailable) return it->first;
  }
  return 0;
}

std::string ModelRegistry::AvailableListLocked(const std::string& model,
                                               const ModelSlot& slot) const {
  std::vector<std::string> versions;
  for (const auto& [version, entry] : slot.versions) {
    if (entry.state == VersionState::kAvailable) {
      versions.push_back(absl::StrCat(version));
    }
  }
  std::vector<std::string> labels;
  for (const auto& [label, version] : slot.labels) {
    labels.push_back(absl::StrCat(label, "=", version));
  }
  return absl::StrCat(
      "model \"", model, "\" has available versions: ",
      versions.empty() ? "none" : absl::StrJoin(versions, ", "),
      "; labels: ", labels.empty() ? "none" : absl::StrJoin(labels, ", "));
}

absl::StatusOr<std::shared_ptr<const LoadedModel>> ModelRegistry::Resolve(
    absl::string_view model, absl::string_view version_selector) const {
  absl::MutexLock lock(&mu_);
  bool any_available = false;
  for (const auto& [name, slot] : models_) {
    for (const auto& [version, entry] : slot.versions) {
      if (entry.state == VersionState::kAvailable) any_available = true;
    }
  }
  std::string name(model);
  if (name.empty()) {
    name = DefaultModelLocked();
    if (name.empty()) {
      std::vector<std::string> names;
      for (const auto& [n, slot] : models_) names.push_back(n);
      if (!any_available) {
        return absl::UnavailableError("no model is loaded yet");
      }
      return absl::NotFoundError(absl::StrCat(
          "model: the server has no default model (--default_model) and "
          "serves several; name one of: ",
          absl::StrJoin(names, ", ")));
    }
  }
  auto found = models_.find(name);
  if (found == models_.end()) {
    if (!any_available) return absl::UnavailableError("no model is loaded yet");
    std::vector<std::string> names;
    for (const auto& [n, slot] : models_)
      names.push_back(absl::StrCat("\"", n, "\""));
    return absl::NotFoundError(absl::StrCat(
        "model: \"", absl::CHexEscape(name), "\" is not served; models: ",
        names.empty() ? "none" : absl::StrJoin(names, ", ")));
  }
  const ModelSlot& slot = found->second;
  int64_t version = 0;
  if (version_selector.empty()) {
    version = DefaultVersionLocked(slot);
    if (version == 0) {
      if (!any_available) {
        return absl::UnavailableError("no model is loaded yet");
      }
      return absl::NotFoundError(
          absl::StrCat("model_version: no version is available; ",
                       AvailableListLocked(name, slot)));
    }
  } else if (absl::ascii_isdigit(
                 static_cast<unsigned char>(version_selector[0]))) {
    const std::optional<int64_t> parsed =
        ParseVersionDirectoryName(version_selector);
    if (!parsed.has_value()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "model_version: \"", absl::CHexEscape(version_selector),
          "\" is neither a version (an integer >= 1, no leading zeros) nor "
          "a label"));
    }
    version = *parsed;
  } else {
    auto label = slot.labels.find(std::string(version_selector));
    if (label == slot.labels.end()) {
      return absl::NotFoundError(absl::StrCat(
          "model_version: no label \"", absl::CHexEscape(version_selector),
          "\" is served; ", AvailableListLocked(name, slot)));
    }
    version = label->second;
  }
  auto entry = slot.versions.find(version);
  if (entry == slot.versions.end() ||
      entry->second.state != VersionState::kAvailable) {
    return absl::NotFoundError(absl::StrCat(
        "model_version: version ", version, " is not available",
        entry == slot.versions.end()
            ? std::string()
            : absl::StrCat(" (", VersionStateName(*entry->second.state), ")"),
        "; ", AvailableListLocked(name, slot)));
  }
  return entry->second.model;
}

std::shared_ptr<const LoadedModel> ModelRegistry::Current() const {
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model = Resolve("", "");
  return model.ok() ? *model : nullptr;
}

bool ModelRegistry::DefaultAvailable() const { return Current() != nullptr; }

std::vector<std::string> ModelRegistry::LabelsOf(
    const LoadedModel& model) const {
  absl::MutexLock lock(&mu_);
  std::vector<std::string> labels;
  auto found = models_.find(model.name);
  if (found == models_.end()) return labels;
  for (const auto& [label, version] : found->second.labels) {
    if (version == model.version) labels.push_back(label);
  }
  return labels;
}

RegistrySnapshot ModelRegistry::Snapshot() const {
  absl::MutexLock lock(&mu_);
  RegistrySnapshot snapshot;
  snapshot.default_model = DefaultModelLocked();
  for (const auto& [name, slot] : models_) {
    ModelStatusSnapshot model;
    model.name = name;
    model.labels = slot.labels;
    for (const auto& [label, version] : slot.wanted_labels) {
      auto served = slot.labels.find(label);
      if (served == slot.labels.end() || served->second != version) {
        model.pending_labels[label] = version;
      }
    }
    model.default_version = DefaultVersionLocked(slot);
    for (const auto& [version, entry] : slot.versions) {
      VersionStatus status;
      status.version = version;
      status.state = *entry.state;
      status.error = entry.error;
      status.error_code = entry.error_code;
      status.checkpoint_path = entry.checkpoint_path;
      status.checkpoint_id = entry.checkpoint_id;
      status.content_sha256 = entry.content_sha256;
      status.fingerprint = entry.fingerprint;
      for (const auto& [label, labelled] : slot.labels) {
        if (labelled == version) status.labels.push_back(label);
      }
      model.versions.push_back(std::move(status));
    }
    snapshot.models.push_back(std::move(model));
  }
  return snapshot;
}

absl::Status ModelRegistry::Transition(const std::string& model,
                                       int64_t version, VersionSlot* slot,
                                       std::optional<VersionState> to) {
  const std::optional<VersionState> from =
      slot == nullptr ? std::nullopt : slot->state;
  // Appearing (nothing -> loading or failed) and going (unloading or failed
  // -> nothing) are the table's ends; every other move is the table's.
  const bool legal = !from.has_value() ? to == VersionState::kLoading ||
                                             to == VersionState::kFailed
                     : !to.has_value() ? *from == VersionState::kUnloading ||
                                             *from == VersionState::kFailed
                                       : IsLegalVersionTransition(*from, *to);
  auto name = [](std::optional<VersionState> state) -> absl::string_view {
    return state.has_value() ? VersionStateName(*state) : "";
  };
  if (!legal) {
    LogEvent(LogLevel::kError, "model_version_illegal_transition",
             {{"model", model},
              {"version", version},
              {"from", from.has_value() ? name(from) : "(new)"},
              {"to", to.has_value() ? name(to) : "(gone)"}});
    return absl::FailedPreconditionError(absl::StrCat(
        "version ", version, " of model \"", model, "\" cannot move from ",
        from.has_value() ? name(from) : "(new)", " to ",
        to.has_value() ? name(to) : "(gone)"));
  }
  if (metrics_ != nullptr) {
    metrics_->SetVersionState(model, version, name(from), name(to));
    if (!to.has_value()) metrics_->ForgetVersion(model, version);
  }
  if (slot != nullptr) slot->state = to;
  return absl::OkStatus();
}

absl::Status ModelRegistry::WarmUp(const Generator& generator) const {
  // Cycle through classes, viewpoints and every output option so that each
  // code path has run once before the model takes traffic.
  std::vector<MotionSpec> specs;
  const int n = std::max(1, options_.warmup_motions);
  for (int i = 0; i < n; ++i) {
    MotionSpec spec;
    spec.class_id = (i * 37) % generator.num_classes();
    spec.viewpoint = i % generator.num_viewpoints();
    spec.seed = 0x5eed + i;
    spec.index = i;
    spec.options.upsample = (i % 2) == 1;
    spec.options.frame =
        (i % 4) >= 2 ? CoordinateFrame::kYUpCentered : CoordinateFrame::kCamera;
    spec.options.include_rotations = true;
    specs.push_back(spec);
  }
  absl::StatusOr<std::vector<Motion>> motions = generator.Generate(specs);
  if (!motions.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("warm-up batch failed: ", motions.status().message()));
  }
  for (const Motion& motion : *motions) {
    if (motion.num_frames < 1 || motion.joints.empty()) {
      return absl::FailedPreconditionError(
          "warm-up batch failed: a motion has no frames");
    }
    for (float v : motion.joints) {
      if (!std::isfinite(v)) {
        return absl::FailedPreconditionError(
            "warm-up batch failed: non-finite joint positions");
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LoadedModel>> ModelRegistry::LoadVersion(
    const std::string& model, int64_t version, const std::string& path,
    const FileFingerprint& fingerprint) {
  absl::MutexLock load_lock(&load_mu_);
  return LoadVersionLocked(model, version, path, fingerprint);
}

absl::StatusOr<std::shared_ptr<const LoadedModel>>
ModelRegistry::LoadVersionLocked(const std::string& model, int64_t version,
                                 const std::string& path,
                                 const FileFingerprint& fingerprint) {
  const absl::Time start = absl::Now();
  {
    absl::MutexLock lock(&mu_);
    ModelSlot& model_slot = models_[model];
    auto [it, inserted] = model_slot.versions.try_emplace(version);
    VersionSlot& slot = it->second;
    if (absl::Status moved =
            Transition(model, version, &slot, VersionState::kLoading);
        !moved.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat("version ", version, " of model \"", model, "\" is ",
                       VersionStateName(*slot.state)));
    }
    slot.error.clear();
    slot.error_code = absl::StatusCode::kOk;
    slot.checkpoint_path = path;
    slot.fingerprint = fingerprint;
  }
  LogEvent(LogLevel::kInfo, "model_load_started",
           {{"model", model}, {"version", version}, {"path", path}});

  absl::Status failure;
  std::shared_ptr<const LoadedModel> loaded;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Load(path, options_.generator_options);
  if (!generator.ok()) {
    failure = generator.status();
  } else if (absl::Status warm = WarmUp(**generator); !warm.ok()) {
    failure = warm;
  } else {
    loaded = std::make_shared<const LoadedModel>(
        std::move(*generator), path, absl::Now(), ++loads_, model, version);
  }
  const absl::Duration took = absl::Now() - start;
  if (loaded == nullptr) {
    const absl::Status status = MapLoadError(failure, path);
    {
      absl::MutexLock lock(&mu_);
      VersionSlot& slot = models_[model].versions[version];
      // kLoading -> kFailed: this load put it in kLoading.
      Transition(model, version, &slot, VersionState::kFailed).IgnoreError();
      slot.error = std::string(status.message());
      slot.error_code = status.code();
    }
    if (metrics_ != nullptr) metrics_->RecordModelLoad(model, false, took);
    LogEvent(LogLevel::kError, "model_load_failed",
             {{"model", model},
              {"version", version},
              {"path", path},
              {"code", absl::StatusCodeToString(status.code())},
              {"error", status.message()}});
    return status;
  }
  {
    absl::MutexLock lock(&mu_);
    ModelSlot& model_slot = models_[model];
    VersionSlot& slot = model_slot.versions[version];
    // kLoading -> kAvailable: this load put it in kLoading.
    Transition(model, version, &slot, VersionState::kAvailable).IgnoreError();
    slot.model = loaded;
    slot.checkpoint_id = loaded->checkpoint_id();
    slot.content_sha256 = loaded->generator->content_checksum();
    ApplyWantedLabelsLocked(model, model_slot);
  }
  if (metrics_ != nullptr) {
    metrics_->RecordModelLoad(model, true, took);
    metrics_->SetModelAvailable(model, version, loaded->checkpoint_id(),
                                loaded->generator->content_checksum(), true);
  }
  LogEvent(LogLevel::kInfo, "model_version_available",
           {{"model", model},
            {"version", version},
            {"path", path},
            {"model_version", loaded->checkpoint_id()},
            {"checksum", loaded->generator->content_checksum()},
            {"serial", loaded->serial},
            {"load_seconds", absl::ToDoubleSeconds(took)}});
  if (options_.on_available) options_.on_available(*loaded);
  return loaded;
}

void ModelRegistry::MarkFailed(const std::string& model, int64_t version,
                               const std::string& error,
                               const FileFingerprint& fingerprint) {
  {
    absl::MutexLock lock(&mu_);
    ModelSlot& model_slot = models_[model];
    auto [it, inserted] = model_slot.versions.try_emplace(version);
    VersionSlot& slot = it->second;
    if (!inserted) {
      if (slot.state != VersionState::kFailed) return;  // loaded: leave it
      if (slot.error == error && slot.fingerprint == fingerprint) {
        return;  // already reported
      }
    } else {
      // (new) -> kFailed is legal.
      Transition(model, version, &slot, VersionState::kFailed).IgnoreError();
    }
    slot.error = error;
    slot.error_code = absl::StatusCode::kFailedPrecondition;
    slot.fingerprint = fingerprint;
    slot.checkpoint_path.clear();
  }
  if (metrics_ != nullptr) {
    metrics_->RecordModelLoad(model, false, absl::ZeroDuration());
  }
  LogEvent(LogLevel::kError, "model_load_failed",
           {{"model", model},
            {"version", version},
            {"code", "FAILED_PRECONDITION"},
            {"error", error}});
}

void ModelRegistry::UnloadLocked(const std::string& model, int64_t version,
                                 VersionSlot& slot, ModelSlot& model_slot) {
  if (!Transition(model, version, &slot, VersionState::kUnloading).ok()) {
    return;  // only an available version unloads
  }
  slot.unloading = slot.model;
  slot.model.reset();
  for (auto it = model_slot.labels.begin(); it != model_slot.labels.end();) {
    it = it->second == version ? model_slot.labels.erase(it) : std::next(it);
  }
  if (metrics_ != nullptr) {
    metrics_->SetModelAvailable(model, version, slot.checkpoint_id,
                                slot.content_sha256, false);
  }
  LogEvent(LogLevel::kInfo, "model_version_unloading",
           {{"model", model},
            {"version", version},
            {"model_version", slot.checkpoint_id}});
}

void ModelRegistry::UnloadVersion(const std::string& model, int64_t version) {
  absl::MutexLock lock(&mu_);
  auto found = models_.find(model);
  if (found == models_.end()) return;
  auto entry = found->second.versions.find(version);
  if (entry == found->second.versions.end() ||
      entry->second.state != VersionState::kAvailable) {
    return;
  }
  UnloadLocked(model, version, entry->second, found->second);
}

void ModelRegistry::ForgetFailedVersion(const std::string& model,
                                        int64_t version) {
  absl::MutexLock lock(&mu_);
  auto found = models_.find(model);
  if (found == models_.end()) return;
  auto entry = found->second.versions.find(version);
  if (entry == found->second.versions.end() ||
      entry->second.state != VersionState::kFailed) {
    return;
  }
  // kFailed -> (gone) is legal.
  Transition(model, version, &entry->second, std::nullopt).IgnoreError();
  found->second.versions.erase(entry);
}

void ModelRegistry::ApplyWantedLabelsLocked(const std::string& model,
                                            ModelSlot& slot) {
  for (auto it = slot.labels.begin(); it != slot.labels.end();) {
    it = slot.wanted_labels.count(it->first) == 0 ? slot.labels.erase(it)
                                                  : std::next(it);
  }
  for (const auto& [label, version] : slot.wanted_labels) {
    auto entry = slot.versions.find(version);
    if (entry == slot.versions.end() ||
        entry->second.state != VersionState::kAvailable) {
      continue;  // keeps the version it names now, if any
    }
    auto [served, inserted] = slot.labels.try_emplace(label, version);
    if (!inserted && served->second == version) continue;
    const int64_t previous = inserted ? 0 : served->second;
    served->second = version;
    LogEvent(LogLevel::kInfo, "model_label_moved",
             {{"model", model},
              {"label", label},
              {"version", version},
              {"previous_version", previous}});
  }
}

void ModelRegistry::SetWantedLabels(
    const std::string& model, const std::map<std::string, int64_t>& labels) {
  absl::MutexLock lock(&mu_);
  auto found = models_.find(model);
  if (found == models_.end()) {
    if (labels.empty()) return;
    found = models_.try_emplace(model).first;
  }
  found->second.wanted_labels = labels;
  ApplyWantedLabelsLocked(model, found->second);
}

int ModelRegistry::ReleaseUnloaded() {
  int released = 0;
  {
    absl::MutexLock lock(&mu_);
    for (auto model = models_.begin(); model != models_.end();) {
      auto& versions = model->second.versions;
      for (auto it = versions.begin(); it != versions.end();) {
        if (it->second.state == VersionState::kUnloading &&
            it->second.unloading.expired()) {
          // kUnloading -> (gone) is legal.
          Transition(model->first, it->first, &it->second, std::nullopt)
              .IgnoreError();
          LogEvent(LogLevel::kInfo, "model_version_unloaded",
                   {{"model", model->first}, {"version", it->first}});
          it = versions.erase(it);
          ++released;
        } else {
          ++it;
        }
      }
      if (versions.empty() && model->second.wanted_labels.empty()) {
        model = models_.erase(model);
      } else {
        ++model;
      }
    }
  }
  // The generator's buffers were freed when its last holder let go; hand the
  // pages back so that resident memory falls after an unload.
  if (released > 0) malloc_trim(0);
  return released;
}

absl::StatusOr<std::shared_ptr<const LoadedModel>>
ModelRegistry::LoadNextVersion(const std::string& model_in,
                               const std::string& path) {
  absl::MutexLock load_lock(&load_mu_);
  std::string model = model_in;
  int64_t version = 1;
  {
    absl::MutexLock lock(&mu_);
    if (model.empty()) model = DefaultModelLocked();
    if (model.empty()) model = kDefaultModelName;
    if (auto found = models_.find(model);
        found != models_.end() && !found->second.versions.empty()) {
      version = found->second.versions.rbegin()->first + 1;
    }
  }
  absl::StatusOr<std::shared_ptr<const LoadedModel>> loaded =
      LoadVersionLocked(model, version, path, FileFingerprint());
  if (!loaded.ok()) {
    // A repository of one keeps no failed versions: the next load takes the
    // same number.
    ForgetFailedVersion(model, version);
    return loaded.status();
  }
  // What to keep is the version policy's, as for a repository: the latest
  // latest_versions available ones, plus those a label names.
  absl::MutexLock lock(&mu_);
  ModelSlot& model_slot = models_[model];
  std::vector<PolicyCandidate> candidates;
  for (const auto& [number, slot] : model_slot.versions) {
    if (slot.state == VersionState::kAvailable) {
      candidates.push_back({number, /*loadable=*/true});
    }
  }
  const std::set<int64_t> keep =
      AspiredVersions(candidates, std::max(1, options_.latest_versions),
                      model_slot.wanted_labels, model_slot.labels);
  for (auto& [number, slot] : model_slot.versions) {
    if (slot.state == VersionState::kAvailable && keep.count(number) == 0) {
      UnloadLocked(model, number, slot, model_slot);
    }
  }
  return loaded;
}

}  // namespace mugl::server
