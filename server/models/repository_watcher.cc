#include "server/models/repository_watcher.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "server/ops/log.h"
#include "server/models/version_policy.h"

namespace mugl::server {

RepositoryWatcher::RepositoryWatcher(RepositoryWatcherOptions options,
                                     ModelRegistry* registry)
    : options_(std::move(options)), registry_(registry) {}

RepositoryWatcher::~RepositoryWatcher() { Stop(); }

absl::Status RepositoryWatcher::PollNow() {
  absl::MutexLock lock(&poll_mu_);
  absl::Status status = PollLocked();
  registry_->ReleaseUnloaded();
  return status;
}

void RepositoryWatcher::Start() {
  absl::MutexLock lock(&mu_);
  if (started_ || stopping_) return;
  started_ = true;
  thread_ = std::thread([this] { Run(); });
}

void RepositoryWatcher::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  if (thread_.joinable()) thread_.join();
}

void RepositoryWatcher::Run() {
  for (;;) {
    {
      absl::MutexLock lock(&mu_);
      auto stopping = [this]()
                          ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_; };
      mu_.AwaitWithTimeout(absl::Condition(&stopping), options_.poll_interval);
      if (stopping_) return;
    }
    if (options_.root.empty()) {
      registry_->ReleaseUnloaded();
    } else {
      PollNow().IgnoreError();  // logged once by PollLocked
    }
  }
}

absl::Status RepositoryWatcher::PollLocked() {
  if (options_.root.empty()) return absl::OkStatus();
  absl::StatusOr<std::vector<RepositoryModel>> scanned =
      ScanModelRepository(options_.root);
  if (!scanned.ok()) {
    const std::string error(scanned.status().message());
    if (error != reported_scan_error_) {
      LogEvent(LogLevel::kError, "model_repository_unreadable",
               {{"root", options_.root}, {"error", error}});
      reported_scan_error_ = error;
    }
    return scanned.status();
  }
  reported_scan_error_.clear();
  const RegistrySnapshot snapshot = registry_->Snapshot();
  std::set<std::string> in_repository;
  for (const RepositoryModel& model : *scanned) {
    in_repository.insert(model.name);
    if (!model.error.empty()) continue;  // unreadable now: leave it as it is
    const ModelStatusSnapshot* known = nullptr;
    for (const ModelStatusSnapshot& m : snapshot.models) {
      if (m.name == model.name) known = &m;
    }
    SyncModel(model, known);
  }
  // Models whose directory is gone: unload everything they have.
  for (const ModelStatusSnapshot& known : snapshot.models) {
    if (in_repository.count(known.name) > 0) continue;
    registry_->SetWantedLabels(known.name, {});
    wanted_labels_.erase(known.name);
    for (const VersionStatus& version : known.versions) {
      registry_->UnloadVersion(known.name, version.version);
      registry_->ForgetFailedVersion(known.name, version.version);
    }
  }
  return absl::OkStatus();
}

void RepositoryWatcher::SyncModel(const RepositoryModel& model,
                                  const ModelStatusSnapshot* known) {
  const std::string& name = model.name;
  // The labels file: a malformed one keeps the labels asked for before.
  if (!model.labels_error.empty()) {
    if (reported_label_errors_[name] != model.labels_error) {
      LogEvent(LogLevel::kError, "model_labels_refused",
               {{"model", name}, {"error", model.labels_error}});
      reported_label_errors_[name] = model.labels_error;
    }
  } else {
    reported_label_errors_.erase(name);
    wanted_labels_[name] = model.labels;
  }
  const std::map<std::string, int64_t>& wanted = wanted_labels_[name];

  auto known_version = [&](int64_t version) -> const VersionStatus* {
    if (known == nullptr) return nullptr;
    for (const VersionStatus& v : known->versions) {
      if (v.version == version) return &v;
    }
    return nullptr;
  };
  // Versions that can be loaded as they are on disk now.
  std::vector<PolicyCandidate> candidates;
  std::set<int64_t> in_repository;
  for (const RepositoryVersion& version : model.versions) {
    in_repository.insert(version.version);
    PolicyCandidate candidate;
    candidate.version = version.version;
    const VersionStatus* status = known_version(version.version);
    if (!version.problem.empty()) {
      registry_->MarkFailed(name, version.version, version.problem,
                            version.fingerprint);
    } else if (status != nullptr && status->state == VersionState::kFailed &&
               status->fingerprint == version.fingerprint &&
               status->checkpoint_path == version.checkpoint_path) {
      // Refused as it is; tried again once the file changes.
    } else {
      candidate.loadable = true;
    }
    candidates.push_back(candidate);
  }

  registry_->SetWantedLabels(name, wanted);
  std::map<std::string, int64_t> served =
      known != nullptr ? known->labels : std::map<std::string, int64_t>();
  std::set<int64_t> aspired =
      AspiredVersions(candidates, options_.latest_versions, wanted, served);

  // Load what is wanted and not yet there, newest first.
  for (auto it = aspired.rbegin(); it != aspired.rend(); ++it) {
    const VersionStatus* status = known_version(*it);
    if (status != nullptr && (status->state == VersionState::kAvailable ||
                              status->state == VersionState::kLoading)) {
      continue;
    }
    if (status != nullptr && status->state == VersionState::kUnloading) {
      // Still finishing its calls: it comes back as soon as they end.
      continue;
    }
    const auto version = std::find_if(
        model.versions.begin(), model.versions.end(),
        [&](const RepositoryVersion& v) { return v.version == *it; });
    if (version == model.versions.end()) continue;  // a served label's, gone
    absl::StatusOr<std::shared_ptr<const LoadedModel>> loaded =
        registry_->LoadVersion(name, version->version, version->checkpoint_path,
                               version->fingerprint);
    if (!loaded.ok()) {
      for (PolicyCandidate& candidate : candidates) {
        if (candidate.version == version->version) candidate.loadable = false;
      }
    }
  }

  // With the loads done (and labels moved), unload what the policy no longer
  // wants, computed from what is now served.
  const RegistrySnapshot after = registry_->Snapshot();
  const ModelStatusSnapshot* now = nullptr;
  for (const ModelStatusSnapshot& m : after.models) {
    if (m.name == name) now = &m;
  }
  if (now == nullptr) return;
  aspired = AspiredVersions(candidates, options_.latest_versions, wanted,
                            now->labels);
  for (const VersionStatus& version : now->versions) {
    if (version.state == VersionState::kAvailable &&
        aspired.count(version.version) == 0) {
      registry_->UnloadVersion(name, version.version);
    }
    if (version.state == VersionState::kFailed &&
        in_repository.count(version.version) == 0) {
      registry_->ForgetFailedVersion(name, version.version);
    }
  }
}

}  // namespace mugl::server
