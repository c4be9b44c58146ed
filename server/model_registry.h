// Holds the model being served and swaps in new ones. Load reads and verifies
// a checkpoint off the serving path, runs a warm-up batch on it, and only then
// swaps it in atomically; a failed load leaves the current model serving.
// Requests pin the model they start on (Current() returns a shared_ptr), so
// the old model lives until its last request lets go.
//
// Who may call it: the server's start-up (first load), the admin service
// (later loads), the services (Current). Thread-safe: Current never waits for
// a load; loads are serialised (a second Load waits for the first).
#ifndef MUGL_SERVER_MODEL_REGISTRY_H_
#define MUGL_SERVER_MODEL_REGISTRY_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "model/generator.h"
#include "server/loaded_model.h"
#include "server/metrics.h"

namespace mugl::server {

struct ModelRegistryOptions {
  // Motions in the warm-up batch each new model must generate (finite
  // output, every option path) before it is swapped in.
  int warmup_motions = 4;
  GeneratorOptions generator_options;
  // Called after each swap, with the new model, outside the registry's locks
  // but before Load returns (loads are serialised, so calls never overlap).
  std::function<void(const LoadedModel&)> on_swap;
};

class ModelRegistry {
 public:
  // `metrics` may be null; it must outlive this.
  ModelRegistry(ModelRegistryOptions options, ServerMetrics* metrics);
  ModelRegistry(const ModelRegistry&) = delete;
  ModelRegistry& operator=(const ModelRegistry&) = delete;

  // The model being served; null until the first successful Load.
  std::shared_ptr<const LoadedModel> Current() const;

  // Loads, validates, warms up and swaps in the checkpoint at `path` (no
  // access policy here: callers decide which paths are allowed). Errors,
  // each naming the path, leave the current model in place:
  //   FAILED_PRECONDITION  missing file, truncated or corrupt (DataLoss),
  //                        another format version, warm-up failure;
  //   INVALID_ARGUMENT     not a checkpoint, malformed or incompatible.
  absl::StatusOr<std::shared_ptr<const LoadedModel>> Load(
      const std::string& path);

 private:
  absl::Status WarmUp(const Generator& generator) const;

  const ModelRegistryOptions options_;
  ServerMetrics* const metrics_;

  absl::Mutex load_mu_;  // held for a whole Load; serialises them
  uint64_t loads_ ABSL_GUARDED_BY(load_mu_) = 0;

  mutable absl::Mutex mu_;  // held only to read or swap current_
  std::shared_ptr<const LoadedModel> current_ ABSL_GUARDED_BY(mu_);
};

// How a failed checkpoint load is reported to clients (see Load).
absl::Status MapLoadError(const absl::Status& error, const std::string& path);

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODEL_REGISTRY_H_
