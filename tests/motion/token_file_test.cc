// Bearer tokens read from files (motion/token_file.h), the rules mugl-server
// --admin_token_file and mugl-client --token-file share.
#include "motion/token_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "gtest/gtest.h"

namespace mugl {
namespace {

// A fresh directory of this test's own (removed at the start of each run).
std::string MakeTempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) /
      ("token_file_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  ASSERT_TRUE(out.good()) << path;
}

TEST(TokenFileTest, TheTokenWithoutSurroundingWhitespace) {
  const std::string dir = MakeTempDir("good");
  WriteFile(dir + "/t", "  tok-123\r\n");
  absl::StatusOr<std::string> token = ReadTokenFile(dir + "/t", "token file");
  ASSERT_TRUE(token.ok()) << token.status();
  EXPECT_EQ(*token, "tok-123");
}

TEST(TokenFileTest, BadFilesAreRefusedWithoutShowingTheToken) {
  const std::string dir = MakeTempDir("bad");
  struct Case {
    std::string name, content;
    absl::StatusCode code;
    std::string says;
  };
  const Case cases[] = {
      {"empty", " \n\t", absl::StatusCode::kInvalidArgument, "is empty"},
      {"space", "sec ret", absl::StatusCode::kInvalidArgument,
       "whitespace or control characters"},
      {"control", std::string("sec\x01ret"), absl::StatusCode::kInvalidArgument,
       "whitespace or control characters"},
      {"delete", "sec\x7fret", absl::StatusCode::kInvalidArgument,
       "whitespace or control characters"},
      {"large", std::string((1 << 20) + 1, 'a'),
       absl::StatusCode::kInvalidArgument, "cannot be read"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir + "/" + c.name;
    WriteFile(path, c.content);
    const absl::Status status = ReadTokenFile(path, "--token-file").status();
    EXPECT_EQ(status.code(), c.code) << status;
    EXPECT_NE(status.message().find("--token-file \"" + path + "\""),
              std::string::npos)
        << status;
    EXPECT_NE(status.message().find(c.says), std::string::npos) << status;
    EXPECT_EQ(status.message().find("ret"), std::string::npos) << status;
  }
  // Missing: NOT_FOUND; a directory is not a regular file.
  EXPECT_EQ(ReadTokenFile(dir + "/missing", "t").status().code(),
            absl::StatusCode::kNotFound);
  ASSERT_EQ(mkdir((dir + "/sub").c_str(), 0700), 0);
  EXPECT_EQ(ReadTokenFile(dir + "/sub", "t").status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl
