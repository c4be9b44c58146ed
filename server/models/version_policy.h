// Which versions of a model should be served: the policy, apart from the
// mechanism that loads and unloads (model_registry.h) and the one that reads
// the repository (repository_watcher.h). As TF Serving's aspired-versions
// policies, it is a pure function of what is known.
//
// The policy: the latest `latest` versions that can be loaded, plus every
// version a label names, where a label moves only to an available version
// (until then it keeps the one it named, which therefore stays). A version
// whose checkpoint was refused is skipped until its file changes, so a broken
// new version never pushes out the one before it.
//
// Who may call it: the repository watcher and the registry (LoadCheckpoint
// without a repository). Stateless; thread-safe.
#ifndef MUGL_SERVER_MODELS_VERSION_POLICY_H_
#define MUGL_SERVER_MODELS_VERSION_POLICY_H_

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace mugl::server {

struct PolicyCandidate {
  int64_t version = 0;
  // In the repository with a checkpoint that has not been refused as it is.
  bool loadable = false;
};

// The versions to have available. `candidates`: the repository's versions
// (any order); `wanted_labels`: the labels file; `served_labels`: the labels
// as served now.
std::set<int64_t> AspiredVersions(
    const std::vector<PolicyCandidate>& candidates, int latest,
    const std::map<std::string, int64_t>& wanted_labels,
    const std::map<std::string, int64_t>& served_labels);

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODELS_VERSION_POLICY_H_
