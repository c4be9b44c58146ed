// Unit tests of mugl-loadgen's bookkeeping: the request plan, the per-request
// motion tally across attempts, and the report's percentiles and totals.
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <memory>
#include <set>

#include "client/loadgen/http_call.h"
#include "client/loadgen/load_options.h"
#include "client/loadgen/load_report.h"
#include "client/loadgen/request_plan.h"
#include "client/loadgen/request_record.h"

namespace mugl::loadgen {
namespace {

v1::Motion MotionOf(const PlannedRequest& plan, int index) {
  v1::Motion motion;
  motion.set_index(index);
  motion.set_seed(plan.seed);
  motion.set_class_id(plan.class_id);
  motion.set_model_version("v1");
  return motion;
}

TEST(LoadOptionsTest, RetryCodesAreGrpcCodeNames) {
  EXPECT_EQ(*ParseRetryCode("UNAVAILABLE"), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(*ParseRetryCode("internal"), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(*ParseRetryCode("UNAUTHENTICATED"),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_FALSE(ParseRetryCode("OK").ok());
  EXPECT_FALSE(ParseRetryCode("14").ok());
  EXPECT_FALSE(ParseRetryCode("").ok());
  LoadOptions options;
  options.concurrency = 1;
  options.requests = 1;
  EXPECT_TRUE(ValidateLoadOptions(options).ok());
  EXPECT_EQ(options.retry_codes, std::vector<std::string>{"UNAVAILABLE"});
  options.retry_codes = {"UNAVAILABLE", "NOPE"};
  absl::Status bad = ValidateLoadOptions(options);
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find("--retry-codes"), std::string::npos);
}

TEST(RequestPlanTest, SeedsAreExplicitDistinctAndRepeatable) {
  RequestPlan plan(7, -1, 120, 4, 1);
  std::set<uint64_t> seeds;
  for (int n = 0; n < 1000; ++n) {
    PlannedRequest r = plan.Get(n);
    EXPECT_NE(r.seed, 0u);
    EXPECT_LT(r.seed, uint64_t{1} << 53);
    EXPECT_GE(r.class_id, 0);
    EXPECT_LT(r.class_id, 120);
    EXPECT_EQ(r.count, 4);
    EXPECT_EQ(r.viewpoint, 1);
    seeds.insert(r.seed);
    EXPECT_EQ(plan.Get(n).seed, r.seed);
  }
  EXPECT_EQ(seeds.size(), 1000u);
  EXPECT_NE(RequestPlan(8, -1, 120, 4, 1).Get(0).seed, plan.Get(0).seed);
  EXPECT_EQ(RequestPlan(7, 5, 120, 4, 1).Get(3).class_id, 5);
}

TEST(RequestRecordTest, TalliesAcrossAttempts) {
  PlannedRequest plan = RequestPlan(1, 3, 120, 4, 0).Get(0);
  RequestRecord record(plan, absl::Now());
  record.BeginAttempt(0);
  record.RecordMotion(MotionOf(plan, 0), absl::Now());
  record.RecordMotion(MotionOf(plan, 1), absl::Now());
  record.EndAttempt(grpc::Status(grpc::StatusCode::UNAVAILABLE, "cut"));
  EXPECT_EQ(record.unique, 2);
  EXPECT_EQ(record.missing(), 2);
  // The retry delivers everything again.
  record.BeginAttempt(1);
  for (int i = 0; i < 4; ++i)
    record.RecordMotion(MotionOf(plan, i), absl::Now());
  record.RecordMotion(MotionOf(plan, 3), absl::Now());  // a server bug
  v1::Motion wrong = MotionOf(plan, 2);
  wrong.set_seed(plan.seed + 1);
  record.RecordMotion(wrong, absl::Now());
  record.RecordMotion(MotionOf(plan, 9), absl::Now());
  record.EndAttempt(grpc::Status::OK);
  record.Finish(absl::Now());
  EXPECT_TRUE(record.ok());
  EXPECT_EQ(record.unique, 4);
  EXPECT_EQ(record.missing(), 0);
  EXPECT_EQ(record.redelivered, 2);
  EXPECT_EQ(record.duplicated, 1);
  EXPECT_EQ(record.invalid, 2);
  EXPECT_TRUE(record.MissingIndices().empty());
  EXPECT_EQ(record.model_version, "v1");
}

TEST(LoadReportTest, PercentilesAreNearestRank) {
  std::vector<double> values;
  for (int i = 1; i <= 100; ++i) values.push_back(i);
  LatencySummary s = Summarize(values);
  EXPECT_EQ(s.samples, 100);
  EXPECT_EQ(s.p50, 50);
  EXPECT_EQ(s.p90, 90);
  EXPECT_EQ(s.p99, 99);
  EXPECT_EQ(s.max, 100);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_EQ(Summarize({}).samples, 0);
  EXPECT_EQ(Summarize({3.0}).p99, 3.0);
}

TEST(LoadReportTest, TotalsAndCleanliness) {
  LoadOptions options;
  options.concurrency = 2;
  options.requests = 2;
  options.count = 2;
  options.targets = {"a:1", "b:2"};
  LoadResult result;
  result.start = absl::Now();
  RequestPlan plan(1, 0, 120, 2, 0);
  for (int n = 0; n < 2; ++n) {
    auto record = std::make_unique<RequestRecord>(plan.Get(n), result.start);
    record->BeginAttempt(n);
    record->RecordMotion(MotionOf(record->plan, 0),
                         result.start + absl::Milliseconds(1));
    if (n == 0) record->RecordMotion(MotionOf(record->plan, 1), absl::Now());
    record->EndAttempt(n == 0 ? grpc::Status::OK
                              : grpc::Status(grpc::StatusCode::INTERNAL, "x"));
    record->Finish(result.start + absl::Milliseconds(10));
    result.records.push_back(std::move(record));
  }
  result.end = result.start + absl::Seconds(1);
  LoadReport report = MakeReport(options, result);
  EXPECT_EQ(report.requests_started, 2);
  EXPECT_EQ(report.requests_ok, 1);
  EXPECT_EQ(report.requests_failed, 1);
  EXPECT_EQ(report.errors_by_code.at("INTERNAL"), 1);
  EXPECT_EQ(report.motions_expected, 4);
  EXPECT_EQ(report.motions_received, 3);
  EXPECT_EQ(report.motions_missing, 1);
  EXPECT_FALSE(report.clean());
  EXPECT_DOUBLE_EQ(report.requests_per_second, 1.0);
  EXPECT_DOUBLE_EQ(report.motions_per_second, 3.0);
  EXPECT_EQ(report.requests_by_target, (std::vector<int64_t>{1, 1}));
  nlohmann::json json = ReportJson(report);
  EXPECT_EQ(json["motions"]["missing"], 1);
  EXPECT_EQ(json["clean"], false);
  EXPECT_NE(ReportText(report).find("NOT clean"), std::string::npos);
  EXPECT_NE(RecordLines(options, result).find("\"missing_indices\":[1]"),
            std::string::npos);
}

v1::Motion MotionOfVersion(const PlannedRequest& plan, int index,
                           int64_t version) {
  v1::Motion motion = MotionOf(plan, index);
  motion.set_model("mugl");
  motion.set_version(version);
  return motion;
}

TEST(LoadOptionsTest, SelectorsGoRoundRobinByRequestNumber) {
  LoadOptions options;
  EXPECT_FALSE(UsesModelSelection(options));
  EXPECT_EQ(SelectorIndexOfRequest(options, 5), -1);
  EXPECT_TRUE(EffectiveSelectors(options).empty());
  options.model = "mugl";
  EXPECT_TRUE(UsesModelSelection(options));
  EXPECT_EQ(EffectiveSelectors(options), std::vector<std::string>{""});
  EXPECT_EQ(SelectorIndexOfRequest(options, 7), 0);
  EXPECT_EQ(SelectorOfRequest(options, 7), "");
  options.model_versions = {"", "2", "stable"};
  const std::vector<std::string> expected = {"", "2", "stable", "", "2"};
  for (int n = 0; n < 5; ++n) {
    EXPECT_EQ(SelectorOfRequest(options, n), expected[n]) << n;
    EXPECT_EQ(SelectorIndexOfRequest(options, n), n % 3);
  }
  options.concurrency = 1;
  options.requests = 1;
  EXPECT_TRUE(ValidateLoadOptions(options).ok());
  options.model = "no spaces";
  EXPECT_NE(ValidateLoadOptions(options).message().find("--model"),
            std::string::npos);
}

TEST(HttpCallTest, RequestBodyNamesTheSelectorsOnlyWhenSet) {
  v1::GenerateRequest request;
  request.set_class_id(3);
  request.set_count(2);
  const std::string plain = *GenerateRequestJson(request);
  EXPECT_EQ(plain.find("model"), std::string::npos) << plain;
  request.set_model("mugl");
  request.set_model_version("canary");
  const nlohmann::json body =
      nlohmann::json::parse(*GenerateRequestJson(request));
  EXPECT_EQ(body["model"], "mugl");
  EXPECT_EQ(body["modelVersion"], "canary");
  EXPECT_EQ(body["classId"], 3);
}

// `body` read as the server reads it (server/http_json.cc: protobuf's JSON
// parser, unknown fields refused).
v1::GenerateRequest AsTheServerReadsIt(const std::string& body) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  options.case_insensitive_enum_parsing = false;
  v1::GenerateRequest request;
  EXPECT_TRUE(
      google::protobuf::util::JsonStringToMessage(body, &request, options).ok())
      << body;
  return request;
}

TEST(HttpCallTest, RequestBodyCarriesEveryFieldInTheServersNames) {
  v1::GenerateRequest request;
  request.set_class_id(7);
  request.set_count(16);
  request.set_seed(18446744073709551615u);
  request.set_viewpoint(2);
  request.set_frame(v1::COORDINATE_FRAME_Y_UP_CENTERED);
  request.set_upsample(true);
  request.set_include_rotations(true);
  request.set_model("mugl");
  request.set_model_version("3");
  const std::string text = *GenerateRequestJson(request);
  const nlohmann::json body = nlohmann::json::parse(text);
  EXPECT_EQ(body, nlohmann::json::parse(R"({"classId": 7, "count": 16,
      "seed": "18446744073709551615", "viewpoint": 2,
      "frame": "COORDINATE_FRAME_Y_UP_CENTERED", "upsample": true,
      "includeRotations": true, "model": "mugl", "modelVersion": "3"})"))
      << text;
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
      AsTheServerReadsIt(text), request));
}

TEST(HttpCallTest, RequestBodyMeansWhatTheHandBuiltOneMeant) {
  // The body as it was built by hand before, every field spelled out.
  v1::GenerateRequest request;
  request.set_class_id(0);
  request.set_count(2);
  request.set_seed(7);
  request.set_include_rotations(true);
  const std::string before =
      R"({"classId":0,"count":2,"seed":"7","viewpoint":0,)"
      R"("frame":"COORDINATE_FRAME_CAMERA","upsample":false,)"
      R"("includeRotations":true})";
  const std::string now = *GenerateRequestJson(request);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
      AsTheServerReadsIt(now), AsTheServerReadsIt(before)))
      << now;
  // Class 0 is sent although it is the default: it is the oneof's choice.
  EXPECT_EQ(nlohmann::json::parse(now)["classId"], 0) << now;
}

TEST(HttpCallTest, RequestBodyCarriesFieldsTheHandBuiltOneLeftOut) {
  v1::GenerateRequest request;
  request.set_class_name("hugging");
  request.set_count(1);
  const std::string text = *GenerateRequestJson(request);
  const nlohmann::json body = nlohmann::json::parse(text);
  EXPECT_EQ(body["className"], "hugging") << text;
  EXPECT_FALSE(body.contains("classId")) << text;
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
      AsTheServerReadsIt(text), request));
}

TEST(HttpCallTest, RequestBodyIsRefusedRatherThanChangedForInvalidUtf8) {
  v1::GenerateRequest request;
  request.set_class_id(1);
  request.set_count(1);
  request.set_model("mugl");
  request.set_model_version("canary\xff");
  absl::StatusOr<std::string> body = GenerateRequestJson(request);
  ASSERT_FALSE(body.ok()) << *body;
  EXPECT_EQ(body.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(RequestRecordTest, CountsServedVersionsAndMixedAttempts) {
  PlannedRequest plan = RequestPlan(1, 3, 120, 3, 0).Get(0);
  RequestRecord record(plan, absl::Now());
  record.BeginAttempt(0);
  record.RecordMotion(MotionOfVersion(plan, 0, 1), absl::Now());
  record.EndAttempt(grpc::Status(grpc::StatusCode::UNAVAILABLE, "cut"));
  // A retry served by another version is not a mixed call...
  record.BeginAttempt(1);
  record.RecordMotion(MotionOfVersion(plan, 0, 2), absl::Now());
  record.RecordMotion(MotionOfVersion(plan, 1, 2), absl::Now());
  EXPECT_FALSE(record.mixed_versions);
  // ...but two versions within one attempt are.
  record.RecordMotion(MotionOfVersion(plan, 2, 3), absl::Now());
  EXPECT_TRUE(record.mixed_versions);
  EXPECT_EQ(record.motions_by_version,
            (std::map<int64_t, int64_t>{{1, 1}, {2, 2}, {3, 1}}));
}

// Request n of `options` (selector n % 3 of {"", "2", "stable"}) ending
// with `code` after motions of `versions` (one motion each).
std::unique_ptr<RequestRecord> FinishedRecord(
    const LoadOptions& options, const RequestPlan& plan, int64_t n,
    grpc::StatusCode code, const std::vector<int64_t>& versions) {
  auto record = std::make_unique<RequestRecord>(plan.Get(n), absl::Now());
  record->selector = SelectorIndexOfRequest(options, n);
  record->BeginAttempt(0);
  for (size_t i = 0; i < versions.size(); ++i) {
    record->RecordMotion(
        MotionOfVersion(record->plan, static_cast<int>(i), versions[i]),
        absl::Now());
  }
  record->EndAttempt(grpc::Status(code, ""));
  record->Finish(absl::Now());
  return record;
}

TEST(LoadReportTest, TalliesEachSelectorAndTheIntegrityCounts) {
  LoadOptions options;
  options.concurrency = 1;
  options.requests = 6;
  options.count = 1;
  options.targets = {"a:1"};
  options.model = "mugl";
  options.model_versions = {"", "2", "stable"};
  RequestPlan plan(1, 0, 120, 1, 0);
  LoadResult result;
  result.start = absl::Now();
  using grpc::StatusCode;
  result.records.push_back(
      FinishedRecord(options, plan, 0, StatusCode::OK, {1}));
  result.records.push_back(
      FinishedRecord(options, plan, 1, StatusCode::OK, {2}));
  result.records.push_back(
      FinishedRecord(options, plan, 2, StatusCode::OK, {1}));
  result.records.push_back(
      FinishedRecord(options, plan, 3, StatusCode::OK, {1}));
  result.records.push_back(
      FinishedRecord(options, plan, 4, StatusCode::NOT_FOUND, {}));
  result.records.push_back(
      FinishedRecord(options, plan, 5, StatusCode::INTERNAL, {}));
  result.end = result.start + absl::Seconds(1);

  LoadReport report = MakeReport(options, result);
  ASSERT_EQ(report.selectors.size(), 3u);
  EXPECT_EQ(report.selectors[0].selector, "");
  EXPECT_EQ(report.selectors[0].calls, 2);
  EXPECT_EQ(report.selectors[0].ok, 2);
  EXPECT_EQ(report.selectors[0].motions_by_version,
            (std::map<int64_t, int64_t>{{1, 2}}));
  EXPECT_EQ(report.selectors[1].calls, 2);
  EXPECT_EQ(report.selectors[1].ok, 1);
  EXPECT_EQ(report.selectors[1].not_found, 1);
  EXPECT_EQ(report.selectors[2].calls, 2);
  EXPECT_EQ(report.selectors[2].other_failures, 1);
  EXPECT_EQ(report.mixed_version_calls, 0);
  EXPECT_EQ(report.pinned_mismatches, 0);
  // Without --allow-not-found the NOT_FOUND is a failure.
  EXPECT_EQ(report.requests_failed, 2);
  EXPECT_EQ(report.requests_not_found_allowed, 0);

  options.allow_not_found = true;
  report = MakeReport(options, result);
  EXPECT_EQ(report.requests_failed, 1);  // the INTERNAL one
  EXPECT_EQ(report.requests_not_found_allowed, 1);
  EXPECT_EQ(report.motions_expected, 5);
  EXPECT_EQ(report.motions_missing, 1);
  nlohmann::json json = ReportJson(report);
  EXPECT_EQ(json["selectors"][1]["selector"], "2");
  EXPECT_EQ(json["selectors"][1]["not_found"], 1);
  EXPECT_EQ(json["selectors"][0]["motions_by_version"]["1"], 2);
  EXPECT_EQ(json["mixed_version_calls"], 0);
  EXPECT_EQ(json["pinned_mismatches"], 0);
  EXPECT_EQ(json["requests"]["not_found_allowed"], 1);
  const std::string text = ReportText(report);
  EXPECT_NE(text.find("selector \"2\"  2 calls, 1 ok, 1 NOT_FOUND, 0 other "
                      "failures; motions by version: version 2 1"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("integrity     0 mixed-version calls, 0 pinned "
                      "mismatches, 1 NOT_FOUND allowed"),
            std::string::npos)
      << text;
}

// --allow-not-found excuses a pinned version that is missing, not a model
// that is: an unpinned call ("" selector) that ends NOT_FOUND still fails
// the run.
TEST(LoadReportTest, AllowNotFoundDoesNotExcuseUnpinnedCalls) {
  LoadOptions options;
  options.concurrency = 1;
  options.requests = 2;
  options.count = 1;
  options.targets = {"a:1"};
  options.model = "gone";
  options.model_versions = {"", "3"};
  options.allow_not_found = true;
  RequestPlan plan(1, 0, 120, 1, 0);
  LoadResult result;
  result.start = absl::Now();
  result.records.push_back(
      FinishedRecord(options, plan, 0, grpc::StatusCode::NOT_FOUND, {}));
  result.records.push_back(
      FinishedRecord(options, plan, 1, grpc::StatusCode::NOT_FOUND, {}));
  result.end = result.start + absl::Seconds(1);
  const LoadReport report = MakeReport(options, result);
  ASSERT_EQ(report.selectors.size(), 2u);
  EXPECT_EQ(report.selectors[0].not_found, 1);
  EXPECT_EQ(report.selectors[1].not_found, 1);
  EXPECT_EQ(report.requests_not_found_allowed, 1);  // the pinned one
  EXPECT_EQ(report.requests_failed, 1);             // the unpinned one
}

TEST(LoadReportTest, PinnedMismatchAndMixedCallsMakeTheRunUnclean) {
  LoadOptions options;
  options.concurrency = 1;
  options.requests = 2;
  options.count = 2;
  options.targets = {"a:1"};
  options.model_versions = {"2"};
  RequestPlan plan(1, 0, 120, 2, 0);
  LoadResult result;
  result.start = absl::Now();
  result.records.push_back(
      FinishedRecord(options, plan, 0, grpc::StatusCode::OK, {2, 2}));
  LoadReport report = MakeReport(options, result);
  EXPECT_TRUE(report.clean());
  EXPECT_EQ(report.pinned_mismatches, 0);
  result.records.push_back(
      FinishedRecord(options, plan, 1, grpc::StatusCode::OK, {2, 3}));
  report = MakeReport(options, result);
  EXPECT_EQ(report.pinned_mismatches, 1);
  EXPECT_EQ(report.mixed_version_calls, 1);
  EXPECT_FALSE(report.clean());
  EXPECT_NE(
      RecordLines(options, result).find("\"model_version_selector\":\"2\""),
      std::string::npos);
}

TEST(LoadReportTest, NoSelectionSectionWithoutTheFlags) {
  LoadOptions options;
  options.concurrency = 1;
  options.requests = 1;
  options.targets = {"a:1"};
  RequestPlan plan(1, 0, 120, 1, 0);
  LoadResult result;
  result.start = absl::Now();
  result.records.push_back(
      FinishedRecord(options, plan, 0, grpc::StatusCode::OK, {0}));
  const LoadReport report = MakeReport(options, result);
  const nlohmann::json json = ReportJson(report);
  EXPECT_FALSE(json.contains("selectors"));
  EXPECT_FALSE(json.contains("mixed_version_calls"));
  EXPECT_FALSE(json["requests"].contains("not_found_allowed"));
  EXPECT_EQ(ReportText(report).find("selector"), std::string::npos);
  EXPECT_EQ(RecordLines(options, result).find("selector"), std::string::npos);
}

}  // namespace
}  // namespace mugl::loadgen
