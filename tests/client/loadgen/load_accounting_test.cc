// Unit tests of mugl-loadgen's bookkeeping: the request plan, the per-request
// motion tally across attempts, and the report's percentiles and totals.
#include <gtest/gtest.h>

#include <memory>
#include <set>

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

}  // namespace
}  // namespace mugl::loadgen
