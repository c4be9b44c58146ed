// Keeps the registry matching a model repository on disk
// (motion/model_repository_layout.h): polls it at an interval, and for each
// model loads the versions the version policy wants (newest first), moves
// labels, and only then unloads what is no longer wanted, so a new version is
// read, verified and warmed up before anything it replaces goes. A version
// that cannot be loaded is FAILED (logged and counted once) and tried again
// when its file changes; the rest keeps serving. If the repository itself
// cannot be read (e.g. a mount went away), nothing is unloaded.
//
// Without a repository (--checkpoint) it only releases unloaded versions
// whose last call has ended (ModelRegistry::ReleaseUnloaded), as it also
// does after every poll.
//
// Who may call it: the server (Start, Stop) and the admin service (PollNow,
// after writing a version). Thread-safe: polls are serialised.
#ifndef MUGL_SERVER_MODELS_REPOSITORY_WATCHER_H_
#define MUGL_SERVER_MODELS_REPOSITORY_WATCHER_H_

#include <map>
#include <set>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "motion/model_repository_layout.h"
#include "server/models/model_registry.h"

namespace mugl::server {

struct RepositoryWatcherOptions {
  // The repository; empty: none (only releases unloaded versions).
  std::string root;
  absl::Duration poll_interval = absl::Seconds(5);  // > 0
  // The policy: the latest this many loadable versions of each model, plus
  // every labelled one (>= 1).
  int latest_versions = 1;
};

class RepositoryWatcher {
 public:
  // `registry` must outlive this.
  RepositoryWatcher(RepositoryWatcherOptions options, ModelRegistry* registry);
  ~RepositoryWatcher();  // Stop()
  RepositoryWatcher(const RepositoryWatcher&) = delete;
  RepositoryWatcher& operator=(const RepositoryWatcher&) = delete;

  const std::string& root() const { return options_.root; }

  // One poll now, on the caller's thread (loads included). The error of a
  // repository that cannot be read; OK otherwise (a version that fails to
  // load is not an error of the poll).
  absl::Status PollNow();

  // Starts the thread that polls every interval; Stop ends it (waiting for a
  // poll in progress). Each at most once.
  void Start();
  void Stop();

 private:
  absl::Status PollLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(poll_mu_);
  void SyncModel(const RepositoryModel& model, const ModelStatusSnapshot* known)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(poll_mu_);
  void Run();

  const RepositoryWatcherOptions options_;
  ModelRegistry* const registry_;

  absl::Mutex poll_mu_;  // held for a whole poll
  // The last repository-level and labels-file errors logged, so each is
  // logged once.
  std::string reported_scan_error_ ABSL_GUARDED_BY(poll_mu_);
  std::map<std::string, std::string> reported_label_errors_
      ABSL_GUARDED_BY(poll_mu_);
  // The labels each model's file last asked for (kept while the file is
  // malformed).
  std::map<std::string, std::map<std::string, int64_t>> wanted_labels_
      ABSL_GUARDED_BY(poll_mu_);

  absl::Mutex mu_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  bool started_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODELS_REPOSITORY_WATCHER_H_
