// The HTTP API's JSON and framing: the fast motion printer against
// protobuf's own, request parsing (both field-name styles, unknown fields
// refused), the status mapping and the error object.
#include "server/http/http_json.h"

#include <google/protobuf/io/coded_stream.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "server/http/http_motion_framing.h"
#include "server/http/http_status.h"

namespace mugl::server {
namespace {

v1::Motion SampleMotion(uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> uniform(-3.0f, 3.0f);
  v1::Motion motion;
  motion.set_index(5);
  motion.set_class_id(52);
  motion.set_class_name("hugging \"quoted\" \"joints\":[] ");
  motion.set_num_people(2);
  motion.set_num_frames(3);
  motion.set_fps(7.5f);
  motion.set_num_joints(24);
  for (int i = 0; i < 3 * 2 * 24 * 3; ++i) motion.add_joints(uniform(random));
  for (int i = 0; i < 3 * 2 * 3; ++i) motion.add_trajectory(uniform(random));
  for (int i = 0; i < 3 * 2 * 24 * 4; ++i) {
    motion.add_rotations(uniform(random) / 3.0f);
  }
  motion.set_frame(v1::COORDINATE_FRAME_Y_UP_CENTERED);
  motion.set_seed(18446744073709551615ull);
  motion.set_viewpoint(2);
  motion.set_model_version("test-v1");
  return motion;
}

TEST(HttpJsonTest, FastMotionJsonReadsBackAsTheSameMessageAsProtobufs) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    v1::Motion motion = SampleMotion(seed);
    // Awkward floats: extremes, subnormals, signed zero, exact integers.
    motion.set_joints(0, std::numeric_limits<float>::max());
    motion.set_joints(1, std::numeric_limits<float>::denorm_min());
    motion.set_joints(2, -0.0f);
    motion.set_joints(3, 1e-38f);
    motion.set_joints(4, 3.0f);
    motion.set_joints(5, -1.17549435e-38f);
    motion.set_trajectory(0, 123456789.0f);
    std::string fast, plain;
    ASSERT_TRUE(PrintMotionJson(motion, &fast).ok());
    ASSERT_TRUE(PrintJson(motion, &plain).ok());
    v1::Motion from_fast, from_plain;
    ASSERT_TRUE(ParseJsonBody(fast, &from_fast).ok()) << fast.substr(0, 300);
    ASSERT_TRUE(ParseJsonBody(plain, &from_plain).ok());
    EXPECT_EQ(from_fast.SerializeAsString(), motion.SerializeAsString());
    // Protobuf's own printer writes -0 as "-0", which reads back as +0: the
    // fast printer keeps the sign ("-0.0").
    from_plain.set_joints(2, -0.0f);
    EXPECT_EQ(from_plain.SerializeAsString(), motion.SerializeAsString());
    EXPECT_EQ(fast.find('\n'), std::string::npos);
  }
}

TEST(HttpJsonTest, FastMotionJsonKeepsEveryOtherFieldAsProtobufPrintsIt) {
  v1::Motion motion = SampleMotion(3);
  motion.clear_rotations();
  motion.set_index(0);  // printed although zero
  std::string fast;
  ASSERT_TRUE(PrintMotionJson(motion, &fast).ok());
  EXPECT_TRUE(absl::StartsWith(fast, "{\"index\":\"0\",\"classId\":52,"))
      << fast.substr(0, 100);
  EXPECT_TRUE(absl::StrContains(fast, "\"rotations\":[]"));
  EXPECT_TRUE(absl::StrContains(fast, "\"seed\":\"18446744073709551615\""));
  EXPECT_TRUE(
      absl::StrContains(fast, "\"frame\":\"COORDINATE_FRAME_Y_UP_CENTERED\""));
  // Non-finite floats as protobuf's mapping spells them.
  motion.set_joints(0, std::nanf(""));
  motion.set_joints(1, std::numeric_limits<float>::infinity());
  motion.set_joints(2, -std::numeric_limits<float>::infinity());
  ASSERT_TRUE(PrintMotionJson(motion, &fast).ok());
  EXPECT_TRUE(absl::StrContains(
      fast, "\"joints\":[\"NaN\",\"Infinity\",\"-Infinity\","));
  v1::Motion back;
  ASSERT_TRUE(ParseJsonBody(fast, &back).ok());
  EXPECT_TRUE(std::isnan(back.joints(0)));
  EXPECT_EQ(back.joints(2), -std::numeric_limits<float>::infinity());
}

TEST(HttpJsonTest, RequestsTakeBothNameStylesAndRefuseUnknownFields) {
  v1::GenerateRequest request;
  ASSERT_TRUE(ParseJsonBody("{\"className\":\"hugging\",\"count\":3,"
                            "\"includeRotations\":true,\"seed\":\"9\"}",
                            &request)
                  .ok());
  EXPECT_EQ(request.class_name(), "hugging");
  EXPECT_EQ(request.count(), 3);
  EXPECT_TRUE(request.include_rotations());
  EXPECT_EQ(request.seed(), 9u);
  ASSERT_TRUE(ParseJsonBody("{\"class_id\":4,\"include_rotations\":true,"
                            "\"frame\":\"COORDINATE_FRAME_Y_UP_CENTERED\"}",
                            &request)
                  .ok());
  EXPECT_EQ(request.class_id(), 4);
  EXPECT_EQ(request.count(), 0);  // cleared first
  EXPECT_EQ(request.frame(), v1::COORDINATE_FRAME_Y_UP_CENTERED);

  const absl::Status unknown =
      ParseJsonBody("{\"classId\":1,\"x\":2}", &request);
  EXPECT_EQ(unknown.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(unknown.message(), "x")) << unknown;
  EXPECT_TRUE(absl::StartsWith(unknown.message(), "body: ")) << unknown;
  EXPECT_EQ(request.class_id(), 0);  // nothing half-parsed is left
  for (const char* bad :
       {"", "{", "null", "[]", "{\"count\":\"many\"}", "{\"count\":1e99}",
        "{\"frame\":\"SIDEWAYS\"}", "{\"classId\":1,\"className\":\"x\"}"}) {
    EXPECT_EQ(ParseJsonBody(bad, &request).code(),
              absl::StatusCode::kInvalidArgument)
        << bad;
  }
}

TEST(HttpStatusTest, RetryAfterOnlyWhereARetryHelps) {
  EXPECT_EQ(RetryAfterSeconds(absl::StatusCode::kResourceExhausted), 1);
  EXPECT_EQ(RetryAfterSeconds(absl::StatusCode::kUnavailable), 1);
  EXPECT_EQ(RetryAfterSeconds(absl::StatusCode::kInvalidArgument), 0);
}

TEST(HttpStatusTest, TheErrorObjectIsValidJsonForAnyMessage) {
  EXPECT_EQ(ErrorObjectJson(absl::InvalidArgumentError(
                "count: 0 is out of range [1, 256]")),
            "{\"code\":\"INVALID_ARGUMENT\",\"message\":\"count: 0 is out of "
            "range [1, 256]\"}");
  EXPECT_EQ(ErrorObjectJson(absl::StatusCode::kInternal, "a \"b\"\n\\ \xff"),
            "{\"code\":\"INTERNAL\",\"message\":\"a \\\"b\\\"\\n\\\\ "
            "\xef\xbf\xbd\"}");
}

TEST(HttpMotionFramingTest, AcceptPicksTheFirstNamedFraming) {
  EXPECT_EQ(MotionFramingForAccept(""), MotionFraming::kNdjson);
  EXPECT_EQ(MotionFramingForAccept("*/*"), MotionFraming::kNdjson);
  EXPECT_EQ(MotionFramingForAccept("text/event-stream"),
            MotionFraming::kServerSentEvents);
  EXPECT_EQ(MotionFramingForAccept("Application/X-Protobuf"),
            MotionFraming::kProtobuf);
  EXPECT_EQ(MotionFramingForAccept(
                "application/x-protobuf, application/x-ndjson;q=0.5"),
            MotionFraming::kProtobuf);
  EXPECT_EQ(MotionFramingForAccept("application/x-ndjson, text/event-stream"),
            MotionFraming::kNdjson);
}

TEST(HttpMotionFramingTest, FramesOfEachFramingReadBack) {
  const v1::Motion motion = SampleMotion(7);
  const absl::Status error = absl::InternalError("broke");
  std::string ndjson;
  ASSERT_TRUE(AppendMotionFrame(MotionFraming::kNdjson, motion, &ndjson).ok());
  AppendErrorFrame(MotionFraming::kNdjson, error, &ndjson);
  AppendEndFrame(MotionFraming::kNdjson, &ndjson);
  const size_t newline = ndjson.find('\n');
  v1::Motion back;
  ASSERT_TRUE(ParseJsonBody(ndjson.substr(0, newline), &back).ok());
  EXPECT_EQ(back.SerializeAsString(), motion.SerializeAsString());
  EXPECT_EQ(ndjson.substr(newline + 1),
            "{\"error\":{\"code\":\"INTERNAL\",\"message\":\"broke\"}}\n");

  std::string sse;
  AppendEndFrame(MotionFraming::kServerSentEvents, &sse);
  EXPECT_EQ(sse, "event: end\ndata: {}\n\n");
  sse.clear();
  AppendErrorFrame(MotionFraming::kServerSentEvents, error, &sse);
  EXPECT_EQ(sse,
            "event: error\ndata: {\"code\":\"INTERNAL\",\"message\":\"broke\"}"
            "\n\n");

  std::string binary;
  ASSERT_TRUE(
      AppendMotionFrame(MotionFraming::kProtobuf, motion, &binary).ok());
  AppendErrorFrame(MotionFraming::kProtobuf, error, &binary);
  google::protobuf::io::CodedInputStream input(
      reinterpret_cast<const uint8_t*>(binary.data()),
      static_cast<int>(binary.size()));
  uint32_t size = 0;
  ASSERT_TRUE(input.ReadVarint32(&size));
  std::string bytes;
  ASSERT_TRUE(input.ReadString(&bytes, static_cast<int>(size)));
  EXPECT_EQ(bytes, motion.SerializeAsString());
  ASSERT_TRUE(input.ReadVarint32(&size));
  EXPECT_EQ(size, 0u);
  EXPECT_EQ(binary.substr(input.CurrentPosition()),
            "{\"code\":\"INTERNAL\",\"message\":\"broke\"}");
}

}  // namespace
}  // namespace mugl::server
