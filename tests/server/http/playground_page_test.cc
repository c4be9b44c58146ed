#include "server/http/playground_page.h"

#include <fstream>
#include <iterator>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/string_view.h"
#include "gtest/gtest.h"

namespace mugl::server {
namespace {

// The page file the build embedded (MUGL_PLAYGROUND_HTML, set by
// tests/server/tests.cmake), byte for byte.
std::string PageOnDisk() {
  std::ifstream in(MUGL_PLAYGROUND_HTML, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot read " << MUGL_PLAYGROUND_HTML;
  return std::string(std::istreambuf_iterator<char>(in),
                     std::istreambuf_iterator<char>());
}

TEST(PlaygroundPageTest, EmbeddedBytesEqualTheFile) {
  const std::string on_disk = PageOnDisk();
  ASSERT_FALSE(on_disk.empty());
  const absl::string_view embedded = PlaygroundPage();
  EXPECT_EQ(embedded.size(), on_disk.size());
  EXPECT_TRUE(embedded == on_disk) << "rebuild: the embedded page is stale";
}

TEST(PlaygroundPageTest, IsOneWholeHtmlDocument) {
  const absl::string_view page = PlaygroundPage();
  EXPECT_TRUE(absl::StartsWith(page, "<!DOCTYPE html>"));
  EXPECT_TRUE(
      absl::EndsWith(absl::StripTrailingAsciiWhitespace(page), "</html>"));
}

// Deployments have no internet: the page names no other host, neither as an
// absolute URL nor protocol-relative ("//host/..."), in HTML, CSS or script.
TEST(PlaygroundPageTest, ReferencesNoOtherHost) {
  const std::string page = absl::AsciiStrToLower(PlaygroundPage());
  for (const char* pattern :
       {"http://", "https://", "src=\"//", "href=\"//", "src='//", "href='//",
        "url(//", "url(\"//", "url('//", "@import", "fetch('//", "fetch(\"//",
        "<base"}) {
    EXPECT_FALSE(absl::StrContains(page, pattern))
        << "the page contains \"" << pattern << "\"";
  }
}

// The download choices of every listed motion: the exporters' formats, with
// SMPL-X (its up axis picked in the panel, z by default) and GLB among them
// (the browser test, tests/integration/browser, clicks them).
TEST(PlaygroundPageTest, OffersEveryDownloadFormat) {
  const absl::string_view page = PlaygroundPage();
  for (const char* entry :
       {"{ format: 'json', label: 'json' }", "{ format: 'npz', label: 'npz' }",
        "{ format: 'bvh', label: 'bvh', rotations: true }",
        "{ format: 'html', label: 'html' }",
        "{ format: 'smplx', label: 'SMPL-X (.npz)', rotations: true",
        "{ format: 'glb', label: 'glTF (.glb)', rotations: true }",
        "url += '&up=' + encodeURIComponent(els.smplxUp.value);"}) {
    EXPECT_TRUE(absl::StrContains(page, entry)) << "no " << entry;
  }
  const size_t select = page.find("<select id=\"smplx-up\">");
  ASSERT_NE(select, absl::string_view::npos);
  const absl::string_view options =
      page.substr(select, page.find("</select>", select) - select);
  const size_t z = options.find("<option value=\"z\">");
  const size_t y = options.find("<option value=\"y\">");
  EXPECT_NE(z, absl::string_view::npos);
  EXPECT_NE(y, absl::string_view::npos);
  EXPECT_LT(z, y) << "z up (the first option) is the default";
  EXPECT_FALSE(absl::StrContains(options, "selected"));
}

// The timeline editor: its elements (the browser test drives them), the
// timeline endpoint for the JSON answer and for the downloads (every format
// of the motions' buttons, SMPL-X with the panel's up axis), relative like
// every URL of the page.
TEST(PlaygroundPageTest, HasTheTimelineEditor) {
  const absl::string_view page = PlaygroundPage();
  for (const char* entry :
       {"<ol id=\"tl-segments\"></ol>", "id=\"tl-add\"", "id=\"tl-generate\"",
        "id=\"tl-result\"", "id=\"tl-summary\"", "id=\"tl-downloads\"",
        "id=\"tl-track\"", "id=\"tl-bar\"", "id=\"tl-playhead\"", "'tl-class'",
        "'tl-seconds'", "'tl-up'", "'tl-down'", "'tl-remove'", "'tl-seg'",
        "fetch('v1/timelines:generate', {",
        "var url = 'v1/timelines:generate?format=' + "
        "encodeURIComponent(format);",
        "getJson('v1/actions' + query)"}) {
    EXPECT_TRUE(absl::StrContains(page, entry)) << "no " << entry;
  }
  // The SMPL-X up axis is passed for the timeline's download too.
  const size_t timeline_download = page.find("function downloadTimeline(");
  ASSERT_NE(timeline_download, absl::string_view::npos);
  EXPECT_NE(page.find("url += '&up=' + encodeURIComponent(els.smplxUp.value);",
                      timeline_download),
            absl::string_view::npos);
}

}  // namespace
}  // namespace mugl::server
