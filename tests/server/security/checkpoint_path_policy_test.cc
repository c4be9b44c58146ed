#include "server/security/checkpoint_path_policy.h"

#include <sys/stat.h>
#include <unistd.h>

#include "gtest/gtest.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::server {
namespace {

using mugl::testing::MakeTempDir;
using mugl::testing::WriteFileBytes;

class CheckpointPathPolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir();
    dir_ = root_ + "/models";
    ASSERT_EQ(::mkdir(dir_.c_str(), 0755), 0);
    ASSERT_EQ(::mkdir((dir_ + "/sub").c_str(), 0755), 0);
    ASSERT_TRUE(WriteFileBytes(dir_ + "/a.mugl", "x").ok());
    ASSERT_TRUE(WriteFileBytes(dir_ + "/sub/b.mugl", "x").ok());
    ASSERT_TRUE(WriteFileBytes(root_ + "/secret", "x").ok());
    ASSERT_EQ(
        ::symlink((root_ + "/secret").c_str(), (dir_ + "/escape.mugl").c_str()),
        0);
    ASSERT_EQ(::symlink((dir_ + "/a.mugl").c_str(),
                        (dir_ + "/inside-link.mugl").c_str()),
              0);
  }

  absl::StatusCode Code(const std::string& path) {
    return ResolveCheckpointPath(dir_, path).status().code();
  }

  std::string root_;
  std::string dir_;
};

TEST_F(CheckpointPathPolicyTest, FilesInsideResolve) {
  absl::StatusOr<std::string> a = ResolveCheckpointPath(dir_, dir_ + "/a.mugl");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(*a, dir_ + "/a.mugl");
  absl::StatusOr<std::string> relative =
      ResolveCheckpointPath(dir_, "sub/b.mugl");
  ASSERT_TRUE(relative.ok()) << relative.status();
  EXPECT_EQ(*relative, dir_ + "/sub/b.mugl");
  EXPECT_EQ(Code("sub/../a.mugl"), absl::StatusCode::kOk);
  EXPECT_EQ(Code("inside-link.mugl"), absl::StatusCode::kOk);
}

TEST_F(CheckpointPathPolicyTest, FilesOutsideArePermissionDenied) {
  EXPECT_EQ(Code(root_ + "/secret"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("../secret"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("escape.mugl"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("/etc/passwd"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code(dir_), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("../missing"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("/nonexistent/x.mugl"), absl::StatusCode::kPermissionDenied);
}

TEST_F(CheckpointPathPolicyTest, MissingInsideIsFailedPrecondition) {
  EXPECT_EQ(Code("missing.mugl"), absl::StatusCode::kFailedPrecondition);
}

TEST_F(CheckpointPathPolicyTest, BadPathsAreInvalidArgument) {
  EXPECT_EQ(Code(""), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Code(std::string(kMaxCheckpointPathBytes + 1, 'a')),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Code(std::string("a\0b", 3)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ResolveCheckpointPath("", "").status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(CheckpointPathPolicyTest, NoDirectoryMeansAnyPath) {
  absl::StatusOr<std::string> path =
      ResolveCheckpointPath("", root_ + "/secret");
  ASSERT_TRUE(path.ok());
  EXPECT_EQ(*path, root_ + "/secret");
}

}  // namespace
}  // namespace mugl::server
