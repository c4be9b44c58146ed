#include "server/models/version_policy.h"

#include <algorithm>

namespace mugl::server {

std::set<int64_t> AspiredVersions(
    const std::vector<PolicyCandidate>& candidates, int latest,
    const std::map<std::string, int64_t>& wanted_labels,
    const std::map<std::string, int64_t>& served_labels) {
  std::vector<int64_t> loadable;
  std::set<int64_t> in_repository;
  for (const PolicyCandidate& candidate : candidates) {
    in_repository.insert(candidate.version);
    if (candidate.loadable) loadable.push_back(candidate.version);
  }
  std::sort(loadable.rbegin(), loadable.rend());
  std::set<int64_t> aspired;
  for (int i = 0; i < latest && i < static_cast<int>(loadable.size()); ++i) {
    aspired.insert(loadable[i]);
  }
  for (const auto& [label, version] : wanted_labels) {
    if (std::find(loadable.begin(), loadable.end(), version) !=
        loadable.end()) {
      aspired.insert(version);
    }
  }
  // A served label keeps its version until the label moves, as long as the
  // version is still in the repository.
  for (const auto& [label, version] : served_labels) {
    if (in_repository.count(version) > 0) aspired.insert(version);
  }
  return aspired;
}

}  // namespace mugl::server
