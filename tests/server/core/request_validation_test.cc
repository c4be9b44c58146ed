#include "server/core/request_validation.h"

#include <string>

#include "gtest/gtest.h"
#include "tests/server/test_models.h"

namespace mugl::server {
namespace {

class RequestValidationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new std::shared_ptr<const LoadedModel>(
        mugl::testing::LoadRandomModel("validation", 1));
  }
  static void TearDownTestSuite() { delete model_; }

  void SetUp() override { ASSERT_NE(*model_, nullptr); }

  static v1::GenerateRequest Valid() {
    v1::GenerateRequest request;
    request.set_class_id(3);
    request.set_count(1);
    request.set_seed(7);
    return request;
  }

  absl::StatusOr<GenerationRequest> Validate(
      const v1::GenerateRequest& request) {
    return ValidateGenerateRequest(request, **model_, limits_,
                                   [] { return uint64_t{42}; });
  }

  // Expects INVALID_ARGUMENT whose message starts with `field`.
  void ExpectInvalid(const v1::GenerateRequest& request,
                     const std::string& field) {
    absl::StatusOr<GenerationRequest> result = Validate(request);
    ASSERT_FALSE(result.ok()) << request.DebugString();
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(result.status().message().substr(0, field.size()), field)
        << result.status();
  }

  static std::shared_ptr<const LoadedModel>* model_;
  RequestLimits limits_;  // max_count 256
};

std::shared_ptr<const LoadedModel>* RequestValidationTest::model_ = nullptr;

TEST_F(RequestValidationTest, ValidRequestResolves) {
  v1::GenerateRequest request = Valid();
  request.set_viewpoint(2);
  request.set_frame(v1::COORDINATE_FRAME_Y_UP_CENTERED);
  request.set_upsample(true);
  request.set_include_rotations(true);
  absl::StatusOr<GenerationRequest> result = Validate(request);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->class_id, 3);
  EXPECT_EQ(result->count, 1);
  EXPECT_EQ(result->seed, 7u);
  EXPECT_EQ(result->viewpoint, 2);
  EXPECT_EQ(result->options.frame, CoordinateFrame::kYUpCentered);
  EXPECT_TRUE(result->options.upsample);
  EXPECT_TRUE(result->options.include_rotations);
}

TEST_F(RequestValidationTest, SeedZeroIsReplacedByAPickedSeed) {
  v1::GenerateRequest request = Valid();
  request.set_seed(0);
  absl::StatusOr<GenerationRequest> result = Validate(request);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->seed, 42u);
  EXPECT_NE(PickRandomSeed(), 0u);
  EXPECT_NE(PickRandomSeed(), PickRandomSeed());
}

TEST_F(RequestValidationTest, ClassIdAtAndPastTheEdges) {
  v1::GenerateRequest request = Valid();
  request.set_class_id(0);
  EXPECT_TRUE(Validate(request).ok());
  request.set_class_id(119);
  EXPECT_TRUE(Validate(request).ok());
  request.set_class_id(120);
  ExpectInvalid(request, "class_id");
  request.set_class_id(-1);
  ExpectInvalid(request, "class_id");
}

TEST_F(RequestValidationTest, ClassNameMatchesCaseInsensitively) {
  v1::GenerateRequest request = Valid();
  request.set_class_name("  CLASS_017 ");
  absl::StatusOr<GenerationRequest> result = Validate(request);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->class_id, 17);
}

TEST_F(RequestValidationTest, UnknownClassNameSuggestsClosest) {
  v1::GenerateRequest request = Valid();
  request.set_class_name("clas_017");
  ExpectInvalid(request, "class_name");
  const absl::Status status = Validate(request).status();
  EXPECT_NE(status.message().find("\"class_017\""), absl::string_view::npos)
      << status;
  request.set_class_name(std::string(257, 'a'));
  ExpectInvalid(request, "class_name");
  request.set_class_name(std::string(256, 'a'));
  ExpectInvalid(request, "class_name");  // unknown, but read
  request.set_class_name("");
  ExpectInvalid(request, "class_name");
}

TEST_F(RequestValidationTest, MissingClassIsInvalid) {
  v1::GenerateRequest request = Valid();
  request.clear_action();
  ExpectInvalid(request, "class_id or class_name");
}

TEST_F(RequestValidationTest, CountAtAndPastTheEdges) {
  v1::GenerateRequest request = Valid();
  request.set_count(256);
  EXPECT_TRUE(Validate(request).ok());
  request.set_count(257);
  ExpectInvalid(request, "count");
  request.set_count(0);
  ExpectInvalid(request, "count");
  request.set_count(-5);
  ExpectInvalid(request, "count");
  limits_.max_count = 4;
  request.set_count(4);
  EXPECT_TRUE(Validate(request).ok());
  request.set_count(5);
  ExpectInvalid(request, "count");
}

TEST_F(RequestValidationTest, ViewpointAtAndPastTheEdges) {
  v1::GenerateRequest request = Valid();
  request.set_viewpoint(2);
  EXPECT_TRUE(Validate(request).ok());
  request.set_viewpoint(3);
  ExpectInvalid(request, "viewpoint");
  request.set_viewpoint(-1);
  ExpectInvalid(request, "viewpoint");
}

TEST_F(RequestValidationTest, UnknownFrameIsInvalid) {
  v1::GenerateRequest request = Valid();
  request.set_frame(static_cast<v1::CoordinateFrame>(2));
  ExpectInvalid(request, "frame");
  request.set_frame(static_cast<v1::CoordinateFrame>(-1));
  ExpectInvalid(request, "frame");
}

}  // namespace
}  // namespace mugl::server
