#include "train/rank_agreement.h"

#include <map>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace mugl {

absl::Status CompareRankFacts(const std::vector<RankFacts>& by_rank) {
  // Every name in first-seen order, and each rank's value of it.
  std::vector<std::string> names;
  std::vector<std::map<std::string, std::string>> values(by_rank.size());
  for (size_t r = 0; r < by_rank.size(); ++r) {
    for (const auto& [name, value] : by_rank[r]) {
      bool seen = false;
      for (const std::string& n : names) seen |= n == name;
      if (!seen) names.push_back(name);
      values[r][name] = value;
    }
  }
  std::vector<std::string> problems;
  for (const std::string& name : names) {
    std::vector<std::string> each;
    bool differ = false;
    for (size_t r = 0; r < by_rank.size(); ++r) {
      auto it = values[r].find(name);
      const std::string v = it == values[r].end() ? "(none)" : it->second;
      each.push_back(absl::StrCat("rank ", r, " has ", v));
      auto first = values[0].find(name);
      const std::string v0 =
          first == values[0].end() ? "(none)" : first->second;
      differ |= v != v0;
    }
    if (differ) {
      problems.push_back(absl::StrCat("ranks disagree on ", name, ": ",
                                      absl::StrJoin(each, ", ")));
    }
  }
  if (problems.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrJoin(problems, "; "));
}

absl::Status CheckRanksAgree(ProcessGroup& group, const RankFacts& facts) {
  nlohmann::json mine = nlohmann::json::array();
  for (const auto& [name, value] : facts) mine.push_back({name, value});
  absl::StatusOr<std::vector<std::string>> all =
      group.AllGatherString(mine.dump(), "the start-up agreement");
  if (!all.ok()) return all.status();
  std::vector<RankFacts> by_rank;
  for (const std::string& text : *all) {
    RankFacts f;
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_array()) {
      for (const nlohmann::json& pair : j) {
        if (pair.is_array() && pair.size() == 2 && pair[0].is_string() &&
            pair[1].is_string()) {
          f.emplace_back(pair[0].get<std::string>(),
                         pair[1].get<std::string>());
        }
      }
    }
    by_rank.push_back(std::move(f));
  }
  return CompareRankFacts(by_rank);
}

}  // namespace mugl
