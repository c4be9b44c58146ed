// Every model version the server serves, by model name and integer version,
// with the labels that name them; the mechanism that loads and unloads them.
// What to load is decided elsewhere (version_policy.h, applied by the
// repository watcher, or Load for a repository of one).
//
// LoadVersion reads and verifies a checkpoint off the serving path and runs a
// warm-up batch on it before the version becomes available; a failed load
// leaves the version FAILED (with its error) and everything else serving.
// Requests pin the version they resolve (a shared_ptr), so a version being
// unloaded lives until its last request lets go; ReleaseUnloaded then forgets
// it and hands the memory back to the system.
//
// Selectors (Resolve): an empty model is the default model (the options', or
// the only model when there is one); an empty version is the model's
// default: the "stable" label if set, else the latest available version; a
// number or a label pins that version: NOT_FOUND, naming what is available,
// when it is not available. Never another version.
//
// Who may call it: the server's start-up, the repository watcher and the
// admin service (loads, unloads, labels); the services (Resolve, Snapshot).
// Thread-safe: Resolve and Snapshot never wait for a load (loads run outside
// the registry's lock); loads are serialised with each other.
#ifndef MUGL_SERVER_MODELS_MODEL_REGISTRY_H_
#define MUGL_SERVER_MODELS_MODEL_REGISTRY_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "model/generator.h"
#include "motion/model_repository_layout.h"
#include "server/models/loaded_model.h"
#include "server/models/model_version_state.h"
#include "server/ops/metrics.h"

namespace mugl::server {

// The model name a --checkpoint is served as when --default_model is empty.
inline constexpr char kDefaultModelName[] = "mugl";

struct ModelRegistryOptions {
  // Motions in the warm-up batch each new version must generate (finite
  // output, every option path) before it is available.
  int warmup_motions = 4;
  GeneratorOptions generator_options;
  // The model of requests that name none; empty: the only model when there
  // is exactly one (Load uses kDefaultModelName then).
  std::string default_model;
  // Load keeps this many latest versions of a model available (>= 1).
  int latest_versions = 1;
  // Called after each version becomes available, with it, outside the
  // registry's lock but before the load returns (loads are serialised, so
  // calls never overlap).
  std::function<void(const LoadedModel&)> on_available;
};

// One version as Snapshot reports it.
struct VersionStatus {
  int64_t version = 0;
  VersionState state = VersionState::kLoading;
  std::string error;                                    // kFailed only
  absl::StatusCode error_code = absl::StatusCode::kOk;  // likewise
  std::string checkpoint_path;
  std::string checkpoint_id;   // the checkpoint's model_version, once read
  std::string content_sha256;  // likewise
  std::vector<std::string> labels;
  FileFingerprint fingerprint;  // of the file loaded or tried
};

struct ModelStatusSnapshot {
  std::string name;
  std::vector<VersionStatus> versions;            // increasing version
  std::map<std::string, int64_t> labels;          // served
  std::map<std::string, int64_t> pending_labels;  // wanted, not served yet
  int64_t default_version = 0;                    // 0: none available
};

struct RegistrySnapshot {
  std::vector<ModelStatusSnapshot> models;  // by name
  std::string default_model;                // empty: none
};

class ModelRegistry {
 public:
  // `metrics` may be null; it must outlive this.
  ModelRegistry(ModelRegistryOptions options, ServerMetrics* metrics);
  ModelRegistry(const ModelRegistry&) = delete;
  ModelRegistry& operator=(const ModelRegistry&) = delete;

  // The version `model` and `version_selector` select (see the top).
  // UNAVAILABLE while nothing at all is available; NOT_FOUND (naming the
  // request field, with what is available) otherwise.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> Resolve(
      absl::string_view model, absl::string_view version_selector) const;
  // Resolve("", ""), or null.
  std::shared_ptr<const LoadedModel> Current() const;
  // The labels that name `model` now, sorted.
  std::vector<std::string> LabelsOf(const LoadedModel& model) const;
  RegistrySnapshot Snapshot() const;
  // Whether the default model has an available version (readiness).
  bool DefaultAvailable() const;

  // --- mechanism ----------------------------------------------------------
  // Loads `path` as `version` of `model` (LOADING while it runs, then
  // AVAILABLE, or FAILED with the error). The version must be new, FAILED or
  // gone; an AVAILABLE or LOADING one is FAILED_PRECONDITION. Labels waiting
  // for it move to it. Errors as MapLoadError.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> LoadVersion(
      const std::string& model, int64_t version, const std::string& path,
      const FileFingerprint& fingerprint);
  // Records that `version` cannot be loaded (e.g. its directory has no
  // checkpoint): FAILED with `error`, logged and counted once per
  // (error, fingerprint).
  void MarkFailed(const std::string& model, int64_t version,
                  const std::string& error, const FileFingerprint& fingerprint);
  // AVAILABLE -> UNLOADING (new requests no longer get it; labels naming it
  // are dropped). No-op for other states.
  void UnloadVersion(const std::string& model, int64_t version);
  // Forgets a FAILED version (gone from the repository).
  void ForgetFailedVersion(const std::string& model, int64_t version);
  // The labels `model`'s labels file wants. Each moves once its version is
  // available (now, or when LoadVersion makes it so); labels not wanted any
  // more are dropped.
  void SetWantedLabels(const std::string& model,
                       const std::map<std::string, int64_t>& labels);
  // Forgets UNLOADING versions whose last request has ended, and models left
  // with no version, and returns the memory to the system (malloc_trim).
  // Returns how many versions it forgot.
  int ReleaseUnloaded();

  // A repository of one (--checkpoint, LoadCheckpoint without a repository):
  // loads `path` as the next version (highest known + 1) of `model` (empty:
  // the default model, else kDefaultModelName), then unloads the available
  // versions of it beyond the latest options.latest_versions.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> LoadNextVersion(
      const std::string& model, const std::string& path);
  // LoadNextVersion("", path).
  absl::StatusOr<std::shared_ptr<const LoadedModel>> Load(
      const std::string& path) {
    return LoadNextVersion("", path);
  }

 private:
  struct VersionSlot {
    // nullopt only between the slot's creation and its first Transition.
    std::optional<VersionState> state;
    std::string error;
    absl::StatusCode error_code = absl::StatusCode::kOk;
    std::string checkpoint_path;
    std::string checkpoint_id;
    std::string content_sha256;
    FileFingerprint fingerprint;
    std::shared_ptr<const LoadedModel> model;    // kAvailable only
    std::weak_ptr<const LoadedModel> unloading;  // kUnloading only
  };
  struct ModelSlot {
    std::map<int64_t, VersionSlot> versions;
    std::map<std::string, int64_t> labels;  // served: available versions
    std::map<std::string, int64_t> wanted_labels;
  };

  absl::Status WarmUp(const Generator& generator) const;
  absl::StatusOr<std::shared_ptr<const LoadedModel>> LoadVersionLocked(
      const std::string& model, int64_t version, const std::string& path,
      const FileFingerprint& fingerprint)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(load_mu_);
  // The default model's name: options, else the only model, else empty.
  std::string DefaultModelLocked() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // 0 if none.
  static int64_t DefaultVersionLocked(const ModelSlot& slot);
  // Every change of a version's state, and its metric
  // (mugl_model_version_state), goes through here: `from` and `to` are
  // nullopt for a version that appears (a new slot) or goes (its slot is
  // erased). A move IsLegalVersionTransition refuses is logged, refused
  // with FailedPrecondition and changes nothing.
  absl::Status Transition(const std::string& model, int64_t version,
                          VersionSlot* slot, std::optional<VersionState> to)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void ApplyWantedLabelsLocked(const std::string& model, ModelSlot& slot)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  std::string AvailableListLocked(const std::string& model,
                                  const ModelSlot& slot) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void UnloadLocked(const std::string& model, int64_t version,
                    VersionSlot& slot, ModelSlot& model_slot)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const ModelRegistryOptions options_;
  ServerMetrics* const metrics_;

  absl::Mutex load_mu_;  // held for a whole load; serialises them
  uint64_t loads_ ABSL_GUARDED_BY(load_mu_) = 0;

  mutable absl::Mutex mu_;  // held briefly: never across a load
  std::map<std::string, ModelSlot> models_ ABSL_GUARDED_BY(mu_);
};

// How a failed checkpoint load is reported to clients:
//   FAILED_PRECONDITION  missing file, truncated or corrupt (DataLoss),
//                        another format version, warm-up failure;
//   INVALID_ARGUMENT     not a checkpoint, malformed or incompatible.
absl::Status MapLoadError(const absl::Status& error, const std::string& path);

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODELS_MODEL_REGISTRY_H_
