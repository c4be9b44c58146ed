#include "motion/regular_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "gtest/gtest.h"

namespace mugl {
namespace {

class RegularFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("regular_file_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(RegularFileTest, ReadsAWholeFileAndSaysItsSize) {
  const std::string path = (dir_ / "f.bin").string();
  const std::string content =
      std::string("mugl\0bytes", 10) + std::string(70000, 'x');
  std::ofstream(path, std::ios::binary) << content;
  absl::StatusOr<RegularFileReader> file = RegularFileReader::Open(path);
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->size_at_open(), content.size());
  EXPECT_EQ(file->path(), path);
  std::string read;
  char buffer[4096];
  while (true) {
    absl::StatusOr<size_t> n = file->Read(buffer, sizeof(buffer));
    ASSERT_TRUE(n.ok()) << n.status();
    if (*n == 0) break;
    read.append(buffer, *n);
  }
  EXPECT_EQ(read, content);
}

TEST_F(RegularFileTest, MovedReaderKeepsReading) {
  const std::string path = (dir_ / "m.txt").string();
  std::ofstream(path) << "abc";
  absl::StatusOr<RegularFileReader> opened = RegularFileReader::Open(path);
  ASSERT_TRUE(opened.ok());
  RegularFileReader file = std::move(*opened);
  char buffer[8];
  absl::StatusOr<size_t> n = file.Read(buffer, sizeof(buffer));
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(std::string(buffer, *n), "abc");
}

TEST_F(RegularFileTest, MissingIsNotFoundAndNamesThePath) {
  const std::string path = (dir_ / "absent").string();
  absl::StatusOr<RegularFileReader> file = RegularFileReader::Open(path);
  EXPECT_EQ(file.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(file.status().message().find(path), std::string::npos);
}

TEST_F(RegularFileTest, DirectoryIsRefused) {
  absl::StatusOr<RegularFileReader> file =
      RegularFileReader::Open(dir_.string());
  EXPECT_EQ(file.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(file.status().message().find("not a regular file"),
            std::string::npos);
}

// A FIFO with no writer: refused at once, not waited on.
TEST_F(RegularFileTest, FifoIsRefusedWithoutWaitingForAWriter) {
  const std::string path = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  absl::StatusOr<RegularFileReader> file = RegularFileReader::Open(path);
  EXPECT_EQ(file.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl
