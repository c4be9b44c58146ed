// mugl-dataset's manifest: fields, comments, paths joined to the manifest's
// folder, windows, and every refusal naming the line.
#include "train/smplx_manifest.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "motion/file_io.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;

TEST(SmplxManifestTest, ParsesSamplesCommentsAndWindows) {
  const std::string text =
      "# class\tperson1\tperson2\tstart\tend\n"
      "\n"
      "hugging\ta_p1.npz\ta_p2.npz\n"
      "3\t/abs/b.npz\t-\t1.5\t4\r\n"
      "  walking towards \tsub/c.npz\t\t\t2.25\n"
      "kicking\td.npz\t-\t0.5\n";
  absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
      ParseSmplxManifest(text, "m.tsv", "/data");
  ASSERT_TRUE(entries.ok()) << entries.status();
  ASSERT_EQ(entries->size(), 4u);
  const SmplxManifestEntry& a = (*entries)[0];
  EXPECT_EQ(a.line, 3);
  EXPECT_EQ(a.class_text, "hugging");
  EXPECT_EQ(a.person1, "/data/a_p1.npz");
  EXPECT_EQ(a.person2, "/data/a_p2.npz");
  EXPECT_FALSE(a.start_seconds.has_value());
  EXPECT_FALSE(a.end_seconds.has_value());
  const SmplxManifestEntry& b = (*entries)[1];
  EXPECT_EQ(b.class_text, "3");
  EXPECT_EQ(b.person1, "/abs/b.npz");
  EXPECT_EQ(b.person2, "");
  EXPECT_DOUBLE_EQ(*b.start_seconds, 1.5);
  EXPECT_DOUBLE_EQ(*b.end_seconds, 4.0);
  const SmplxManifestEntry& c = (*entries)[2];
  EXPECT_EQ(c.class_text, "walking towards");
  EXPECT_EQ(c.person1, "/data/sub/c.npz");
  EXPECT_FALSE(c.start_seconds.has_value());
  EXPECT_DOUBLE_EQ(*c.end_seconds, 2.25);
  EXPECT_DOUBLE_EQ(*(*entries)[3].start_seconds, 0.5);
  EXPECT_FALSE((*entries)[3].end_seconds.has_value());

  // Without a base folder the paths stay as written.
  EXPECT_EQ((*ParseSmplxManifest("x\ty.npz\n", "m", ""))[0].person1, "y.npz");
}

TEST(SmplxManifestTest, RefusesBadLinesNamingThem) {
  struct Case {
    std::string text;
    std::string message;
  };
  const Case cases[] = {
      {"# nothing\n\n", "lists no sample"},
      {"hugging\n", "line 1: has 1 tab-separated fields"},
      {"a\tb\tc\t1\t2\t3\n", "has 6 tab-separated fields"},
      {"ok\tx.npz\n\ty.npz\n", "line 2: the class is empty"},
      {"a\t-\n", "the person-1 file is missing"},
      {"a\tx.npz\t-\tsoon\n", "start 'soon' is not a number"},
      {"a\tx.npz\t-\t-1\n", "start '-1'"},
      {"a\tx.npz\t-\t0\tnan\n", "end 'nan'"},
      {"a\tx.npz\t-\t2\t1\n", "end 1 s is not after the start 2 s"},
      {"a\tx.npz\t-\t-\t0\n", "end 0 s is not after the start 0 s"},
      {std::string("a\tx\0y.npz\n", 10), "NUL"},
      {"a\t" + std::string(9000, 'x') + "\n", "longer than 8192 bytes"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
        ParseSmplxManifest(c.text, "m.tsv", "/d");
    ASSERT_FALSE(entries.ok()) << c.text;
    EXPECT_EQ(entries.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(entries.status().message(), HasSubstr("m.tsv"));
    EXPECT_THAT(entries.status().message(), HasSubstr(c.message)) << c.text;
  }
}

TEST(SmplxManifestTest, ReadsAFileRelativeToItsFolder) {
  const std::string dir =
      ::testing::TempDir() + "/smplx_manifest_test_" + std::to_string(getpid());
  ASSERT_TRUE(EnsureDirectory(dir).ok());
  ASSERT_TRUE(WriteFileAtomically(dir + "/m.tsv", "0\tm1.npz\n").ok());
  absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
      ReadSmplxManifest(dir + "/m.tsv");
  ASSERT_TRUE(entries.ok()) << entries.status();
  EXPECT_EQ((*entries)[0].person1, dir + "/m1.npz");
  EXPECT_EQ(ReadSmplxManifest(dir + "/none.tsv").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace mugl
