// SerializeStoredZip: archives read back by an independent reader
// (tests/common/stored_zip_reader.h) and by Python's zipfile when present,
// deterministic bytes, and every refused name and Zip64 case.
#include "motion/zip_archive.h"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/common/stored_zip_reader.h"

namespace mugl {
namespace {

using Files = std::vector<std::pair<std::string, std::string>>;

// Files of several kinds: text, binary with every byte value, empty, in a
// folder, with a non-ASCII (UTF-8) name.
Files SampleFiles() {
  std::string binary;
  for (int i = 0; i < 256 * 40; ++i) binary.push_back(static_cast<char>(i));
  return {{"readme.txt", "hello\n"},
          {"data.bin", binary},
          {"empty", ""},
          {"motions/hugging_seed7_0000.json", "{\"a\": 1}"},
          {"caf\xc3\xa9.bvh", "HIERARCHY\n"}};
}

TEST(ZipArchiveTest, RoundTripsThroughAZipReader) {
  const Files files = SampleFiles();
  absl::StatusOr<std::string> zip = SerializeStoredZip(files);
  ASSERT_TRUE(zip.ok()) << zip.status();
  EXPECT_EQ(testing::ReadStoredZip(*zip), files);
  // The UTF-8 flag (bit 11) on the non-ASCII name only, in its local header.
  const size_t utf8 = zip->find("caf\xc3\xa9.bvh");
  ASSERT_NE(utf8, std::string::npos);
  EXPECT_EQ(testing::ZipLe(*zip, utf8 - 30 + 6, 2), 0x0800u);
  EXPECT_EQ(testing::ZipLe(*zip, 6, 2), 0u);
}

TEST(ZipArchiveTest, SameFilesGiveTheSameBytes) {
  absl::StatusOr<std::string> a = SerializeStoredZip(SampleFiles());
  absl::StatusOr<std::string> b = SerializeStoredZip(SampleFiles());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(ZipArchiveTest, AnEmptyArchiveIsValid) {
  absl::StatusOr<std::string> zip = SerializeStoredZip({});
  ASSERT_TRUE(zip.ok()) << zip.status();
  EXPECT_EQ(zip->size(), 22u);  // the end record alone
  EXPECT_TRUE(testing::ReadStoredZip(*zip).empty());
}

TEST(ZipArchiveTest, CrcIsZipsCrc32) {
  // The check value of CRC-32/ISO-HDLC.
  EXPECT_EQ(ZipCrc32("123456789"), 0xcbf43926u);
  EXPECT_EQ(ZipCrc32(""), 0u);
  const std::string binary = SampleFiles()[1].second;
  EXPECT_EQ(ZipCrc32(binary), testing::BitwiseCrc32(binary));
  // Continued over pieces.
  EXPECT_EQ(ZipCrc32("6789", ZipCrc32("12345")), 0xcbf43926u);
  EXPECT_EQ(ZipCrc32("123456789", 0), 0xcbf43926u);
  EXPECT_EQ(ZipCrc32("", ZipCrc32(binary)), ZipCrc32(binary));
}

TEST(ZipArchiveTest, BadNamesRefused) {
  const std::vector<std::string> bad = {"",
                                        "/etc/passwd",
                                        "\\windows",
                                        "..",
                                        "../up",
                                        "a/../../b",
                                        "a/..",
                                        "a\\..\\b",
                                        std::string("a\0b", 3),
                                        std::string(70000, 'x')};
  for (const std::string& name : bad) {
    absl::StatusOr<std::string> zip = SerializeStoredZip({{name, "x"}});
    EXPECT_EQ(zip.status().code(), absl::StatusCode::kInvalidArgument)
        << "'" << name.substr(0, 20) << "'";
  }
  EXPECT_EQ(
      SerializeStoredZip({{"a", "x"}, {"b", "y"}, {"a", "z"}}).status().code(),
      absl::StatusCode::kInvalidArgument);
  // Names that only look like the refused ones are files like any other.
  const Files fine = {{"..a", "1"}, {"a..", "2"}, {"a/...", "3"}, {".", "4"}};
  absl::StatusOr<std::string> zip = SerializeStoredZip(fine);
  ASSERT_TRUE(zip.ok()) << zip.status();
  EXPECT_EQ(testing::ReadStoredZip(*zip), fine);
}

TEST(ZipArchiveTest, Zip64CasesRefused) {
  // 65535 entries need Zip64's count; one fewer does not.
  Files many;
  for (int i = 0; i < 0xffff; ++i) many.emplace_back(absl::StrCat(i), "");
  EXPECT_EQ(SerializeStoredZip(many).status().code(),
            absl::StatusCode::kInvalidArgument);
  many.pop_back();
  absl::StatusOr<std::string> zip = SerializeStoredZip(many);
  ASSERT_TRUE(zip.ok()) << zip.status();
  EXPECT_EQ(testing::ZipLe(*zip, zip->size() - 22 + 10, 2), 0xfffeu);
}

TEST(ZipArchiveTest, PythonZipfileReadsIt) {
  const char* python = "/usr/bin/python3";
  if (std::system(absl::StrCat(python, " -c 'import zipfile' >/dev/null 2>&1")
                      .c_str()) != 0) {
    GTEST_SKIP() << "no python3 with zipfile; skipping";
  }
  absl::StatusOr<std::string> zip = SerializeStoredZip(SampleFiles());
  ASSERT_TRUE(zip.ok());
  const std::string path = ::testing::TempDir() + "/zip_archive_test.zip";
  std::ofstream(path, std::ios::binary) << *zip;
  const std::string check = absl::StrCat(
      python, " -c \"import zipfile, sys; z = zipfile.ZipFile('", path,
      "'); sys.exit(z.testzip() is not None or z.namelist() != ['readme.txt', "
      "'data.bin', 'empty', 'motions/hugging_seed7_0000.json', "
      "'caf\\u00e9.bvh'] or z.read('readme.txt') != b'hello\\\\n')\"");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

}  // namespace
}  // namespace mugl
