#include "client/loadgen/load_report.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/cli/exit_code.h"

namespace mugl::loadgen {
namespace {

double Ms(absl::Duration d) { return absl::ToDoubleMilliseconds(d); }

// The nearest-rank percentile `p` (0..100) of sorted values.
double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const size_t rank = static_cast<size_t>(
      std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1];
}

nlohmann::json LatencyJson(const LatencySummary& s) {
  return {{"samples", s.samples}, {"mean", s.mean}, {"p50", s.p50},
          {"p90", s.p90},         {"p99", s.p99},   {"max", s.max}};
}

std::string CodesText(const std::map<std::string, int64_t>& codes) {
  if (codes.empty()) return "none";
  std::vector<std::string> parts;
  for (const auto& [code, n] : codes)
    parts.push_back(absl::StrCat(code, " ", n));
  return absl::StrJoin(parts, ", ");
}

// A pinned request that ended NOT_FOUND, with --allow-not-found.
bool IsAllowedNotFound(const LoadOptions& options,
                       const RequestRecord& record) {
  return options.allow_not_found && record.selector >= 0 &&
         record.final_code == grpc::StatusCode::NOT_FOUND &&
         !SelectorOfRequest(options, record.plan.number).empty();
}

// The version number `selector` pins, if it is one.
std::optional<int64_t> PinnedNumber(absl::string_view selector) {
  int64_t number = 0;
  if (selector.empty() ||
      !std::all_of(selector.begin(), selector.end(),
                   [](char c) { return c >= '0' && c <= '9'; }) ||
      !absl::SimpleAtoi(selector, &number)) {
    return std::nullopt;
  }
  return number;
}

// Adds `record` to its selector's tally and to the integrity counts.
void TallySelector(const LoadOptions& options, const RequestRecord& record,
                   LoadReport* r) {
  if (record.mixed_versions) ++r->mixed_version_calls;
  if (record.selector < 0 ||
      record.selector >= static_cast<int>(r->selectors.size())) {
    return;
  }
  SelectorTally& tally = r->selectors[record.selector];
  ++tally.calls;
  if (record.ok()) {
    ++tally.ok;
  } else if (record.final_code == grpc::StatusCode::NOT_FOUND) {
    ++tally.not_found;
  } else {
    ++tally.other_failures;
  }
  for (const auto& [version, motions] : record.motions_by_version) {
    tally.motions_by_version[version] += motions;
  }
  const std::optional<int64_t> pinned =
      PinnedNumber(SelectorOfRequest(options, record.plan.number));
  if (pinned.has_value()) {
    for (const auto& [version, motions] : record.motions_by_version) {
      if (version != *pinned && motions > 0) {
        ++r->pinned_mismatches;
        break;
      }
    }
  }
}

std::string VersionsText(const std::map<int64_t, int64_t>& versions) {
  if (versions.empty()) return "none";
  std::vector<std::string> parts;
  for (const auto& [version, motions] : versions) {
    parts.push_back(absl::StrCat("version ", version, " ", motions));
  }
  return absl::StrJoin(parts, ", ");
}

nlohmann::json VersionsJson(const std::map<int64_t, int64_t>& versions) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [version, motions] : versions) {
    j[absl::StrCat(version)] = motions;
  }
  return j;
}

}  // namespace

LatencySummary Summarize(std::vector<double> milliseconds) {
  LatencySummary s;
  if (milliseconds.empty()) return s;
  std::sort(milliseconds.begin(), milliseconds.end());
  s.samples = static_cast<int64_t>(milliseconds.size());
  double sum = 0;
  for (double v : milliseconds) sum += v;
  s.mean = sum / static_cast<double>(milliseconds.size());
  s.p50 = Percentile(milliseconds, 50);
  s.p90 = Percentile(milliseconds, 90);
  s.p99 = Percentile(milliseconds, 99);
  s.max = milliseconds.back();
  return s;
}

bool LoadReport::clean() const {
  return requests_failed == 0 && requests_skipped == 0 &&
         motions_missing == 0 && motions_duplicated == 0 &&
         motions_invalid == 0 && mixed_version_calls == 0 &&
         pinned_mismatches == 0;
}

LoadReport MakeReport(const LoadOptions& options, const LoadResult& result) {
  LoadReport r;
  r.mode = options.concurrency > 0 ? "closed" : "open";
  r.protocol = options.protocol == "http"
                   ? absl::StrCat("http ", options.http_framing)
                   : options.protocol;
  r.concurrency = options.concurrency;
  r.rate = options.rate;
  r.count = options.count;
  r.targets = options.targets;
  r.elapsed_seconds = absl::ToDoubleSeconds(result.end - result.start);
  r.requests_by_target.assign(options.targets.size(), 0);
  r.model_selection = UsesModelSelection(options);
  r.model = options.model;
  for (const std::string& selector : EffectiveSelectors(options)) {
    SelectorTally tally;
    tally.selector = selector;
    r.selectors.push_back(std::move(tally));
  }
  std::vector<double> latencies, first_motions;
  for (const std::unique_ptr<RequestRecord>& record : result.records) {
    ++r.requests_started;
    const bool allowed_not_found = IsAllowedNotFound(options, *record);
    if (record->ok()) {
      ++r.requests_ok;
      latencies.push_back(Ms(record->finished - record->scheduled));
    } else {
      if (allowed_not_found) {
        ++r.requests_not_found_allowed;
      } else {
        ++r.requests_failed;
      }
      ++r.errors_by_code[client::StatusCodeName(record->final_code)];
    }
    TallySelector(options, *record, &r);
    if (record->first_motion.has_value()) {
      first_motions.push_back(Ms(*record->first_motion - record->scheduled));
    }
    const int64_t attempts =
        static_cast<int64_t>(record->attempt_targets.size());
    if (attempts > 1) {
      ++r.requests_retried;
      r.retry_attempts += attempts - 1;
    }
    for (grpc::StatusCode code : record->attempt_codes) {
      if (code != grpc::StatusCode::OK) {
        ++r.attempt_errors_by_code[client::StatusCodeName(code)];
      }
    }
    if (!record->attempt_targets.empty()) {
      ++r.requests_by_target[record->attempt_targets.front()];
    }
    if (!record->model_version.empty()) {
      ++r.requests_by_model_version[record->model_version];
    }
    if (!allowed_not_found) {
      r.motions_expected += record->plan.count;
      r.motions_missing += record->missing();
    }
    r.motions_received += record->unique;
    r.motions_duplicated += record->duplicated;
    r.motions_redelivered += record->redelivered;
    r.motions_invalid += record->invalid;
  }
  r.requests_skipped = result.skipped;
  if (r.elapsed_seconds > 0) {
    r.requests_per_second = r.requests_ok / r.elapsed_seconds;
    r.motions_per_second = r.motions_received / r.elapsed_seconds;
    r.offered_rate = r.requests_started / r.elapsed_seconds;
  }
  r.latency_ms = Summarize(std::move(latencies));
  r.time_to_first_motion_ms = Summarize(std::move(first_motions));
  return r;
}

std::string ReportText(const LoadReport& r) {
  std::string text;
  const std::string load =
      r.mode == "closed"
          ? absl::StrCat("closed loop, concurrency ", r.concurrency)
          : absl::StrFormat("open loop, %.1f requests/s", r.rate);
  absl::StrAppendFormat(&text, "mugl-loadgen: %s, count %d, %s, %.2f s, %s\n",
                        load, r.count, r.protocol, r.elapsed_seconds,
                        absl::StrJoin(r.targets, " "));
  absl::StrAppendFormat(
      &text,
      "requests      %d started, %d ok, %d failed, %d retried (%d extra "
      "attempts), %d skipped\n",
      r.requests_started, r.requests_ok, r.requests_failed, r.requests_retried,
      r.retry_attempts, r.requests_skipped);
  absl::StrAppendFormat(&text,
                        "throughput    %.1f requests/s, %.1f motions/s\n",
                        r.requests_per_second, r.motions_per_second);
  const LatencySummary& l = r.latency_ms;
  absl::StrAppendFormat(&text,
                        "latency ms    p50 %.2f  p90 %.2f  p99 %.2f  max %.2f  "
                        "mean %.2f\n",
                        l.p50, l.p90, l.p99, l.max, l.mean);
  const LatencySummary& f = r.time_to_first_motion_ms;
  absl::StrAppendFormat(&text,
                        "first motion  p50 %.2f  p90 %.2f  p99 %.2f  max %.2f "
                        "ms\n",
                        f.p50, f.p90, f.p99, f.max);
  absl::StrAppendFormat(
      &text,
      "motions       %d expected, %d received, %d missing, %d duplicated, "
      "%d redelivered, %d invalid\n",
      r.motions_expected, r.motions_received, r.motions_missing,
      r.motions_duplicated, r.motions_redelivered, r.motions_invalid);
  absl::StrAppend(&text, "errors        ", CodesText(r.errors_by_code),
                  " (attempts: ", CodesText(r.attempt_errors_by_code), ")\n");
  std::vector<std::string> per_target;
  for (size_t t = 0; t < r.targets.size(); ++t) {
    per_target.push_back(
        absl::StrCat(r.targets[t], " ", r.requests_by_target[t]));
  }
  absl::StrAppend(&text, "targets       ", absl::StrJoin(per_target, ", "),
                  "\n");
  absl::StrAppend(&text, "models        ",
                  CodesText(r.requests_by_model_version), "\n");
  if (r.model_selection) {
    absl::StrAppend(&text, "model         ",
                    r.model.empty() ? "(the server's default)" : r.model, "\n");
    for (const SelectorTally& t : r.selectors) {
      absl::StrAppendFormat(
          &text,
          "selector %-4s %d calls, %d ok, %d NOT_FOUND, %d other failures; "
          "motions by version: %s\n",
          absl::StrCat("\"", t.selector, "\""), t.calls, t.ok, t.not_found,
          t.other_failures, VersionsText(t.motions_by_version));
    }
    absl::StrAppendFormat(&text,
                          "integrity     %d mixed-version calls, %d pinned "
                          "mismatches, %d NOT_FOUND allowed\n",
                          r.mixed_version_calls, r.pinned_mismatches,
                          r.requests_not_found_allowed);
  }
  absl::StrAppend(&text, "tally         ", r.clean() ? "clean" : "NOT clean",
                  "\n");
  return text;
}

nlohmann::json ReportJson(const LoadReport& r) {
  nlohmann::json j;
  j["mode"] = r.mode;
  j["protocol"] = r.protocol;
  j["concurrency"] = r.concurrency;
  j["rate"] = r.rate;
  j["count"] = r.count;
  j["targets"] = r.targets;
  j["elapsed_seconds"] = r.elapsed_seconds;
  j["requests"] = {
      {"started", r.requests_started},      {"ok", r.requests_ok},
      {"failed", r.requests_failed},        {"retried", r.requests_retried},
      {"retry_attempts", r.retry_attempts}, {"skipped", r.requests_skipped}};
  j["requests_per_second"] = r.requests_per_second;
  j["motions_per_second"] = r.motions_per_second;
  j["offered_requests_per_second"] = r.offered_rate;
  j["latency_ms"] = LatencyJson(r.latency_ms);
  j["time_to_first_motion_ms"] = LatencyJson(r.time_to_first_motion_ms);
  j["motions"] = {{"expected", r.motions_expected},
                  {"received", r.motions_received},
                  {"missing", r.motions_missing},
                  {"duplicated", r.motions_duplicated},
                  {"redelivered", r.motions_redelivered},
                  {"invalid", r.motions_invalid}};
  j["errors_by_code"] = r.errors_by_code;
  j["attempt_errors_by_code"] = r.attempt_errors_by_code;
  j["requests_by_target"] = r.requests_by_target;
  j["requests_by_model_version"] = r.requests_by_model_version;
  if (r.model_selection) {
    j["requests"]["not_found_allowed"] = r.requests_not_found_allowed;
    j["model"] = r.model;
    nlohmann::json selectors = nlohmann::json::array();
    for (const SelectorTally& t : r.selectors) {
      selectors.push_back(
          {{"selector", t.selector},
           {"calls", t.calls},
           {"ok", t.ok},
           {"not_found", t.not_found},
           {"other_failures", t.other_failures},
           {"motions_by_version", VersionsJson(t.motions_by_version)}});
    }
    j["selectors"] = selectors;
    j["mixed_version_calls"] = r.mixed_version_calls;
    j["pinned_mismatches"] = r.pinned_mismatches;
  }
  j["clean"] = r.clean();
  return j;
}

std::string RecordLines(const LoadOptions& options, const LoadResult& result) {
  std::string lines;
  for (const std::unique_ptr<RequestRecord>& record : result.records) {
    std::vector<std::string> codes;
    for (grpc::StatusCode code : record->attempt_codes) {
      codes.push_back(client::StatusCodeName(code));
    }
    std::vector<std::string> targets;
    for (int t : record->attempt_targets) targets.push_back(options.targets[t]);
    nlohmann::json line = {
        {"number", record->plan.number},
        {"seed", record->plan.seed},
        {"class_id", record->plan.class_id},
        {"count", record->plan.count},
        {"viewpoint", record->plan.viewpoint},
        {"code", client::StatusCodeName(record->final_code)},
        {"message", record->final_message},
        {"attempts", codes},
        {"targets", targets},
        {"received", record->unique},
        {"missing_indices", record->MissingIndices()},
        {"duplicated", record->duplicated},
        {"redelivered", record->redelivered},
        {"invalid", record->invalid},
        {"latency_ms", Ms(record->finished - record->scheduled)},
        {"model_version", record->model_version}};
    if (record->selector >= 0) {
      line["model_version_selector"] =
          SelectorOfRequest(options, record->plan.number);
      line["motions_by_version"] = VersionsJson(record->motions_by_version);
      line["mixed_versions"] = record->mixed_versions;
    }
    absl::StrAppend(&lines, line.dump(), "\n");
  }
  return lines;
}

}  // namespace mugl::loadgen
