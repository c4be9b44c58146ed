// The HTML export: the page is self-contained and embeds the motion y-up; and,
// when Debian's chromium is installed, headless screenshots at two frames
// (chosen with "#frame=N") differ and show both skeletons in their colours.
#include "motion/export/html_writer.h"

#include <png.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/exporter.h"
#include "motion/export/html_template.h"
#include "motion/export/yup_motion.h"
#include "motion/motion.h"
#include "tests/common/shared_data.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

constexpr char kDataStart[] =
    "<script type=\"application/json\" id=\"motion-data\">";

// The JSON embedded in the page.
nlohmann::json EmbeddedData(const std::string& page) {
  const size_t start = page.find(kDataStart);
  if (start == std::string::npos) return nullptr;
  const size_t from = start + sizeof(kDataStart) - 1;
  const size_t end = page.find("</script>", from);
  if (end == std::string::npos) return nullptr;
  return nlohmann::json::parse(page.substr(from, end - from), nullptr, false);
}

TEST(HtmlWriterTest, SelfContainedWithTheMotionYUp) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const Motion m = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 7, 1, {})[0];
  absl::StatusOr<std::string> page = MotionToHtml(m, context);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(page->find("@@MUGL_"), std::string::npos);
  // Nothing is fetched: no external scripts, styles, images or fonts.
  for (const char* needle : {"http://", "https://", "src=", "<link", "@import",
                             "url(", "fetch(", "XMLHttpRequest"}) {
    EXPECT_EQ(page->find(needle), std::string::npos) << needle;
  }
  const nlohmann::json data = EmbeddedData(*page);
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["schema"], "mugl.motion.v1");
  EXPECT_EQ(data["frame"], "y_up_centered");
  EXPECT_FALSE(data.contains("rotations"));
  EXPECT_EQ(data["num_people"], 2);
  absl::StatusOr<Motion> yup = MotionInYUp(m, context);
  ASSERT_TRUE(yup.ok());
  ASSERT_EQ(data["joints"].size(), static_cast<size_t>(m.num_frames));
  const int last = m.num_frames - 1;
  const size_t at = ((static_cast<size_t>(last) * 2 + 1) * 24 + 15) * 3;
  EXPECT_EQ(data["joints"][last][1][15][1].get<float>(), yup->joints[at + 1]);
  EXPECT_NE(page->find("<title>class_"), std::string::npos);
}

TEST(HtmlWriterTest, ClassNamesCannotBreakOutOfThePage) {
  const Generator& generator = testing::RandomGenerator();
  ExportContext context = testing::ContextOf(generator);
  context.class_names[0] = "</script><script>alert(1)</script><!-- & \"'";
  const Motion m = testing::Generate(generator, 0, 7, 1, {})[0];
  absl::StatusOr<std::string> page = MotionToHtml(m, context);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->find("alert(1)</script>"), std::string::npos);
  EXPECT_NE(page->find("&lt;/script&gt;&lt;script&gt;alert(1)"),
            std::string::npos);
  const nlohmann::json data = EmbeddedData(*page);
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["class_name"], context.class_names[0]);
}

// --- headless Chromium -------------------------------------------------------

std::string FindChromium() {
  const char* env = std::getenv("MUGL_CHROMIUM");
  if (env != nullptr && *env != '\0') return env;
  struct stat info;
  for (const char* path : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (stat(path, &info) == 0) return path;
  }
  return "";
}

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
};

bool ReadPng(const std::string& path, Image* image) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return false;
  png.format = PNG_FORMAT_RGB;
  image->width = static_cast<int>(png.width);
  image->height = static_cast<int>(png.height);
  image->rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image->rgb.data(), 0, nullptr)) {
    png_image_free(&png);
    return false;
  }
  return true;
}

// Takes a 800x600 screenshot of `url`; false (with a message) on failure.
bool Screenshot(const std::string& chromium, const std::string& url,
                const std::string& png, const std::string& work_dir) {
  const std::string profile = testing::MakeTempDir();
  const std::string command = absl::StrCat(
      "timeout 120 '", chromium,
      "' --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --hide-scrollbars "
      "--user-data-dir='",
      profile, "' --window-size=800,600 --screenshot='", png, "' '", url,
      "' > '", work_dir, "/chromium.log' 2>&1");
  const int status = std::system(command.c_str());
  std::system(absl::StrCat("rm -rf '", profile, "'").c_str());
  if (status != 0) {
    ADD_FAILURE() << "chromium failed (" << status << "): "
                  << testing::ReadFileOrEmpty(work_dir + "/chromium.log");
    return false;
  }
  return true;
}

struct ColourStats {
  int count = 0;
  int min_x = 1 << 30, max_x = -1, min_y = 1 << 30, max_y = -1;
};

// Pixels within 30 (sum of channel differences) of `rgb`, in the drawing
// area (below the caption, above the controls).
ColourStats CountColour(const Image& image, const unsigned char* rgb) {
  ColourStats stats;
  for (int y = 80; y < image.height - 50; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const unsigned char* p = image.rgb.data() + (y * image.width + x) * 3;
      const int d = std::abs(p[0] - rgb[0]) + std::abs(p[1] - rgb[1]) +
                    std::abs(p[2] - rgb[2]);
      if (d > 30) continue;
      ++stats.count;
      stats.min_x = std::min(stats.min_x, x);
      stats.max_x = std::max(stats.max_x, x);
      stats.min_y = std::min(stats.min_y, y);
      stats.max_y = std::max(stats.max_y, y);
    }
  }
  return stats;
}

void ExpectScreenshotsShowTheMotion(const Motion& m,
                                    const ExportContext& context,
                                    bool expect_upright) {
  const std::string chromium = FindChromium();
  if (chromium.empty()) {
    GTEST_SKIP() << "Chromium is not installed (apt-get install chromium, or "
                    "set MUGL_CHROMIUM); skipping the screenshot test";
  }
  const std::string dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> paths =
      ExportMotions({&m, 1}, ExportFormat::kHtml, dir, context);
  ASSERT_TRUE(paths.ok()) << paths.status();
  ASSERT_EQ(paths->size(), 1u);
  ASSERT_GE(m.num_frames, 2);
  const int frames[2] = {0, std::max(1, m.num_frames * 2 / 3)};
  Image images[2];
  for (int i = 0; i < 2; ++i) {
    const std::string png = absl::StrCat(dir, "/frame", frames[i], ".png");
    ASSERT_TRUE(Screenshot(
        chromium, absl::StrCat("file://", (*paths)[0], "#frame=", frames[i]),
        png, dir));
    ASSERT_TRUE(ReadPng(png, &images[i])) << png;
    ASSERT_EQ(images[i].width, 800);
    ASSERT_EQ(images[i].height, 600);
    std::printf("screenshot: %s (kept if MUGL_KEEP_TEST_FILES is set)\n",
                png.c_str());
    for (int p = 0; p < m.num_people; ++p) {
      const ColourStats stats = CountColour(images[i], kHtmlPersonRgb[p]);
      EXPECT_GT(stats.count, 150)
          << "person " << p + 1 << " at frame " << frames[i] << " in " << png;
      if (expect_upright && stats.count > 0) {
        // Standing people are taller than wide on screen.
        EXPECT_GT(stats.max_y - stats.min_y, stats.max_x - stats.min_x)
            << "person " << p + 1 << " at frame " << frames[i];
      }
    }
    // Not a blank page: the grid is there too.
    const unsigned char grid[3] = {0x3a, 0x3f, 0x4b};
    EXPECT_GT(CountColour(images[i], grid).count, 500) << png;
  }
  int differing = 0;
  for (size_t k = 0; k < images[0].rgb.size(); k += 3) {
    differing += images[0].rgb[k] != images[1].rgb[k] ||
                 images[0].rgb[k + 1] != images[1].rgb[k + 1] ||
                 images[0].rgb[k + 2] != images[1].rgb[k + 2];
  }
  EXPECT_GT(differing, 200)
      << "frames " << frames[0] << " and " << frames[1] << " look the same";
}

TEST(HtmlWriterChromiumTest, RandomCheckpointTwoPeople) {
  const Generator& generator = testing::RandomGenerator();
  const Motion m = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 7, 1, {})[0];
  ExpectScreenshotsShowTheMotion(m, testing::ContextOf(generator),
                                 /*expect_upright=*/false);
}

TEST(HtmlWriterChromiumTest, PublishedHugging) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  const Generator& generator = *testing::PublishedGenerator();
  const std::vector<std::string>& names = generator.manifest().class_names;
  const int hugging = static_cast<int>(
      std::find(names.begin(), names.end(), "hugging") - names.begin());
  ASSERT_LT(hugging, static_cast<int>(names.size()));
  const Motion m = testing::Generate(generator, hugging, 7, 1, {})[0];
  ASSERT_EQ(m.num_people, 2);
  ExpectScreenshotsShowTheMotion(m, testing::ContextOf(generator),
                                 /*expect_upright=*/true);
}

}  // namespace
}  // namespace mugl
