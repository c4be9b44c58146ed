// mugl-eval's charts: several training runs' loss curves on one chart.
#include "train/eval_plots.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "train/svg_plot.h"

namespace mugl {
namespace {

std::string WriteLog(const std::string& name, double scale, double seconds) {
  const std::string path =
      absl::StrCat(::testing::TempDir(), "/", name, "_", getpid(), ".jsonl");
  std::ofstream out(path);
  for (int e = 0; e < 4; ++e) {
    out << "{\"epoch\": " << e << ", \"loss\": " << scale * (4 - e)
        << ", \"l3d\": " << scale * 0.5 / (e + 1)
        << ", \"seconds\": " << seconds << "}\n";
  }
  return path;
}

// Minimal well-formedness: one root element, every tag closed in order.
bool WellFormed(const std::string& svg) {
  std::vector<std::string> open;
  size_t p = 0;
  while ((p = svg.find('<', p)) != std::string::npos) {
    const size_t end = svg.find('>', p);
    if (end == std::string::npos) return false;
    std::string tag = svg.substr(p + 1, end - p - 1);
    p = end + 1;
    if (tag.empty()) return false;
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return false;
      open.pop_back();
      if (open.empty() && svg.find('<', p) != std::string::npos) return false;
    } else if (tag.back() != '/') {
      open.push_back(tag.substr(0, tag.find(' ')));
    }
  }
  return open.empty();
}

TEST(LossCurvesSvgTest, SeveralRunsWithLegendNames) {
  const std::string a = WriteLog("run_a", 1.0, 30);
  const std::string b = WriteLog("run_b", 2.0, 90);
  LossChartOptions o;
  o.terms = {"loss", "l3d"};
  o.minutes = true;
  absl::StatusOr<std::string> svg =
      LossCurvesSvg({{a, "fast & new"}, {b, "published"}}, o);
  ASSERT_TRUE(svg.ok()) << svg.status();
  EXPECT_TRUE(WellFormed(*svg)) << *svg;
  EXPECT_THAT(*svg, ::testing::StartsWith("<svg"));
  EXPECT_THAT(*svg, ::testing::HasSubstr("fast &amp; new: loss"));
  EXPECT_THAT(*svg, ::testing::HasSubstr("published: l3d"));
  EXPECT_THAT(*svg, ::testing::HasSubstr("minutes"));
  // Two runs x two terms; the second run in its own colour, terms dashed.
  size_t lines = 0;
  for (size_t p = svg->find("<polyline"); p != std::string::npos;
       p = svg->find("<polyline", p + 1)) {
    ++lines;
  }
  EXPECT_EQ(lines, 4u);
  EXPECT_THAT(*svg, ::testing::HasSubstr("#d62728"));
  EXPECT_THAT(*svg, ::testing::HasSubstr("stroke-dasharray"));
  // Run b's last point is at 4 x 90 s = 6 minutes: the axis reaches 6.
  EXPECT_THAT(*svg, ::testing::HasSubstr(">6<"));

  // One term: the legend is the run's name alone; unnamed: its path.
  absl::StatusOr<std::string> one = LossCurvesSvg({{a, ""}, {b, "b"}}, {});
  ASSERT_TRUE(one.ok());
  EXPECT_TRUE(WellFormed(*one));
  EXPECT_THAT(*one, ::testing::HasSubstr(">b</text>"));
  EXPECT_THAT(*one, ::testing::HasSubstr(a));

  LossChartOptions bad;
  bad.terms = {"nope"};
  EXPECT_FALSE(LossCurvesSvg({{a, "a"}}, bad).ok());
  EXPECT_FALSE(LossCurvesSvg({{a + ".missing", "a"}}, {}).ok());
}

TEST(LossCurvesSvgTest, SingleRunChartAsBefore) {
  const std::string a = WriteLog("run_single", 1.0, 30);
  absl::StatusOr<std::string> svg = LossCurveSvg(a);
  ASSERT_TRUE(svg.ok());
  EXPECT_TRUE(WellFormed(*svg));
  EXPECT_THAT(*svg, ::testing::HasSubstr(">l3d</text>"));
  EXPECT_THAT(*svg, ::testing::HasSubstr(">seq</text>"));
}

}  // namespace
}  // namespace mugl
