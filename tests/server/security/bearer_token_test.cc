#include "server/security/bearer_token.h"

#include "gtest/gtest.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::server {
namespace {

TEST(BearerTokenTest, ConstantTimeEquals) {
  EXPECT_TRUE(ConstantTimeEquals("secret", "secret"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_FALSE(ConstantTimeEquals("secret", "secreT"));
  EXPECT_FALSE(ConstantTimeEquals("secret", "secret2"));
  EXPECT_FALSE(ConstantTimeEquals("secret", ""));
  EXPECT_FALSE(ConstantTimeEquals("", "secret"));
}

TEST(BearerTokenTest, DisabledAcceptsAnything) {
  BearerTokenCheck check("");
  EXPECT_FALSE(check.enabled());
  EXPECT_TRUE(check.Check("").ok());
  EXPECT_TRUE(check.Check("Bearer whatever").ok());
}

TEST(BearerTokenTest, EnabledNeedsTheExactToken) {
  BearerTokenCheck check("s3cret");
  EXPECT_TRUE(check.Check("Bearer s3cret").ok());
  EXPECT_TRUE(check.Check("bearer s3cret").ok());
  for (const char* bad : {"", "s3cret", "Bearer", "Bearer ", "Bearer s3cre",
                          "Bearer s3cret2", "Basic s3cret", "Bearer S3CRET"}) {
    const absl::Status status = check.Check(bad);
    EXPECT_EQ(status.code(), absl::StatusCode::kUnauthenticated) << bad;
    EXPECT_EQ(status.message().find("s3cret"), absl::string_view::npos);
  }
}

TEST(BearerTokenTest, ReadTokenFile) {
  const std::string dir = mugl::testing::MakeTempDir();
  ASSERT_TRUE(mugl::testing::WriteFileBytes(dir + "/t", "  tok-123\n").ok());
  absl::StatusOr<std::string> token = ReadTokenFile(dir + "/t");
  ASSERT_TRUE(token.ok()) << token.status();
  EXPECT_EQ(*token, "tok-123");

  ASSERT_TRUE(mugl::testing::WriteFileBytes(dir + "/empty", " \n").ok());
  EXPECT_EQ(ReadTokenFile(dir + "/empty").status().code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(mugl::testing::WriteFileBytes(dir + "/two", "a b").ok());
  EXPECT_EQ(ReadTokenFile(dir + "/two").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadTokenFile(dir + "/missing").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace mugl::server
