#include "motion/file_io.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;
using ::testing::UnorderedElementsAre;

class FileIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("file_io_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string PathOf(const std::string& name) const {
    return (dir_ / name).string();
  }
  // The names in the test folder: a left-over temporary shows up here.
  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    return names;
  }
  static std::string Content(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in),
                       std::istreambuf_iterator<char>());
  }

  std::filesystem::path dir_;
};

TEST_F(FileIoTest, RoundTrip) {
  const std::string path = PathOf("f.bin");
  const std::string content =
      std::string("mugl\0bytes", 10) + std::string(100000, 'x');
  ASSERT_TRUE(WriteFileAtomically(path, content).ok());
  absl::StatusOr<std::string> read = ReadWholeFile(path, kNoFileSizeLimit);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, content);
  EXPECT_THAT(Names(), UnorderedElementsAre("f.bin"));

  ASSERT_TRUE(WriteFileAtomically(PathOf("empty"), "").ok());
  EXPECT_EQ(*ReadWholeFile(PathOf("empty"), 0), "");
}

TEST_F(FileIoTest, ReplacesAnExistingFile) {
  const std::string path = PathOf("f.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "the old, longer content").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "new").ok());
  EXPECT_EQ(Content(path), "new");
  EXPECT_THAT(Names(), UnorderedElementsAre("f.txt"));
}

TEST_F(FileIoTest, NewFilesGetTheModeLessTheUmask) {
  const mode_t umask_now = ::umask(0);  // no other thread runs here
  ::umask(umask_now);
  struct stat st;
  ASSERT_TRUE(WriteFileAtomically(PathOf("default"), "x").ok());
  ASSERT_EQ(::stat(PathOf("default").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0666 & ~umask_now);
  ASSERT_TRUE(WriteFileAtomically(PathOf("0644"), "x", 0644).ok());
  ASSERT_EQ(::stat(PathOf("0644").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644 & ~umask_now);
}

TEST_F(FileIoTest, StreamingWriterStagesThenCommits) {
  const std::string path = PathOf("f.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "old").ok());
  absl::StatusOr<AtomicFileWriter> writer = AtomicFileWriter::Create(path);
  ASSERT_TRUE(writer.ok()) << writer.status();
  EXPECT_EQ(writer->path(), path);
  EXPECT_THAT(writer->temp_path(), HasSubstr(path + ".tmp."));
  ASSERT_TRUE(writer->Append("one, ").ok());
  ASSERT_TRUE(writer->Append("").ok());
  ASSERT_TRUE(writer->Append("two").ok());
  EXPECT_EQ(Content(path), "old");  // nothing visible before Commit
  EXPECT_EQ(Names().size(), 2u);
  ASSERT_TRUE(writer->Commit().ok());
  EXPECT_EQ(Content(path), "one, two");
  EXPECT_THAT(Names(), UnorderedElementsAre("f.txt"));
  EXPECT_EQ(writer->Commit().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(writer->Append("x").code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Content(path), "one, two");
}

TEST_F(FileIoTest, AWriterDroppedBeforeCommitLeavesTheOldFile) {
  const std::string path = PathOf("f.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "old").ok());
  {
    absl::StatusOr<AtomicFileWriter> writer = AtomicFileWriter::Create(path);
    ASSERT_TRUE(writer.ok()) << writer.status();
    ASSERT_TRUE(writer->Append("half of the new").ok());
    AtomicFileWriter moved = *std::move(writer);  // the temporary moves too
    EXPECT_EQ(Names().size(), 2u);
  }
  EXPECT_EQ(Content(path), "old");
  EXPECT_THAT(Names(), UnorderedElementsAre("f.txt"));
}

TEST_F(FileIoTest, TheWriterOfALibraryThatWritesToAPath) {
  const std::string path = PathOf("f.h5");
  absl::StatusOr<AtomicFileWriter> writer = AtomicFileWriter::Create(path);
  ASSERT_TRUE(writer.ok()) << writer.status();
  {
    std::ofstream library(writer->temp_path(),
                          std::ios::binary | std::ios::trunc);
    library << "written by the library";
  }
  ASSERT_TRUE(writer->Commit().ok());
  EXPECT_EQ(Content(path), "written by the library");
  EXPECT_THAT(Names(), UnorderedElementsAre("f.h5"));
}

TEST_F(FileIoTest, AMissingFolderFailsWithNotFound) {
  const std::string path = PathOf("no/such/folder/f.txt");
  const absl::Status status = WriteFileAtomically(path, "x");
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr(path));
  EXPECT_THAT(status.message(), HasSubstr("No such file or directory"));
  EXPECT_TRUE(Names().empty());
}

TEST_F(FileIoTest, APathThatIsAFolderIsLeftAndNoTemporaryStays) {
  const std::string path = PathOf("folder");
  std::filesystem::create_directories(path + "/inside");
  const absl::Status status = WriteFileAtomically(path, "x");
  EXPECT_FALSE(status.ok());
  EXPECT_THAT(status.message(), HasSubstr("cannot write " + path));
  EXPECT_THAT(status.message(), HasSubstr("rename"));
  EXPECT_TRUE(std::filesystem::is_directory(path + "/inside"));
  EXPECT_THAT(Names(), UnorderedElementsAre("folder"));
}

TEST_F(FileIoTest, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  const std::string path = PathOf("f.bin");
  ASSERT_TRUE(WriteFileAtomically(path, "old").ok());
  // A file size limit makes write(2) stop short, then fail with EFBIG.
  struct rlimit saved;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const absl::Status status =
      WriteFileAtomically(path, std::string(100000, 'n'));
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(status.code(), absl::StatusCode::kOutOfRange);  // EFBIG
  EXPECT_THAT(status.message(), HasSubstr("cannot write " + path));
  EXPECT_EQ(Content(path), "old");
  EXPECT_THAT(Names(), UnorderedElementsAre("f.bin"));
}

TEST_F(FileIoTest, ReadingAMissingFileIsNotFound) {
  const std::string path = PathOf("missing");
  const absl::Status status = ReadWholeFile(path, kNoFileSizeLimit).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr(path));
}

TEST_F(FileIoTest, ReadingAFolderIsInvalidArgument) {
  const absl::Status status =
      ReadWholeFile(dir_.string(), kNoFileSizeLimit).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("not a regular file"));
}

TEST_F(FileIoTest, ReadingAFifoIsRefusedWithoutWaiting) {
  const std::string path = PathOf("fifo");
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  // No writer ever opens it: a read that waited would hang the test.
  const absl::Status status = ReadWholeFile(path, kNoFileSizeLimit).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr(path));
}

TEST_F(FileIoTest, TheSizeLimitAtAndPastItsEdge) {
  const std::string path = PathOf("ten");
  ASSERT_TRUE(WriteFileAtomically(path, "0123456789").ok());
  absl::StatusOr<std::string> at_limit = ReadWholeFile(path, 10);
  ASSERT_TRUE(at_limit.ok()) << at_limit.status();
  EXPECT_EQ(*at_limit, "0123456789");
  const absl::Status past = ReadWholeFile(path, 9).status();
  EXPECT_EQ(past.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(past.message(), path + " is 10 bytes, more than the limit of 9");
}

TEST_F(FileIoTest, TwoWritersOfOnePathNeverInterleave) {
  const std::string path = PathOf("shared");
  const std::string a(300000, 'a'), b(200000, 'b');
  constexpr int kRounds = 40;
  std::vector<absl::Status> results(2 * kRounds);
  auto write = [&](const std::string& content, int first) {
    for (int i = 0; i < kRounds; ++i) {
      results[first + i] = WriteFileAtomically(path, content);
    }
  };
  std::thread writer_a(write, std::cref(a), 0);
  std::thread writer_b(write, std::cref(b), kRounds);
  // Reads while both write: always one of the two, whole.
  for (int i = 0; i < 200; ++i) {
    absl::StatusOr<std::string> read = ReadWholeFile(path, kNoFileSizeLimit);
    if (!read.ok()) {
      EXPECT_EQ(read.status().code(), absl::StatusCode::kNotFound);
      continue;
    }
    EXPECT_TRUE(*read == a || *read == b) << "read " << read->size();
  }
  writer_a.join();
  writer_b.join();
  for (const absl::Status& status : results) EXPECT_TRUE(status.ok()) << status;
  const std::string last = Content(path);
  EXPECT_TRUE(last == a || last == b) << "final " << last.size();
  EXPECT_THAT(Names(), UnorderedElementsAre("shared"));
}

TEST(EnsureDirectoryTest, CreatesParentsAndRefusesAFile) {
  const std::string root =
      ::testing::TempDir() + "/ensure_directory_" + std::to_string(::getpid());
  EXPECT_TRUE(EnsureDirectory("").ok());
  EXPECT_TRUE(EnsureDirectory(root + "/a/b").ok());
  EXPECT_TRUE(std::filesystem::is_directory(root + "/a/b"));
  EXPECT_TRUE(EnsureDirectory(root + "/a/b").ok());
  ASSERT_TRUE(WriteFileAtomically(root + "/file", "x").ok());
  EXPECT_EQ(EnsureDirectory(root + "/file").code(),
            absl::StatusCode::kInternal);
  std::filesystem::remove_all(root);
}

TEST(JoinPathTest, NeverDoublesTheSlash) {
  EXPECT_EQ(JoinPath("", "f"), "f");
  EXPECT_EQ(JoinPath("out", "f"), "out/f");
  EXPECT_EQ(JoinPath("out/", "f"), "out/f");
  EXPECT_EQ(JoinPath("/", "f"), "/f");
}

}  // namespace
}  // namespace mugl
