// MMD as the published metric code computes it (checked against a direct
// double loop of its formula), the sweep's aggregation, and the charts.
#include "train/mmd.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "train/eval.h"
#include "train/svg_plot.h"

namespace mugl {
namespace {

// The published rkhs_mmd, literally: mean over the m x m matrix of
// kxx + kyy - 2 kxy (m == n).
double Direct(const std::vector<float>& x, const std::vector<float>& y, int m,
              int dim, double h) {
  auto k = [&](const float* a, const float* b) {
    double d = 0;
    for (int i = 0; i < dim; ++i) {
      const double e = static_cast<double>(a[i]) - b[i];
      d += e * e;
    }
    return std::exp(-d / h);
  };
  double sum = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      sum += k(&x[i * dim], &x[j * dim]) + k(&y[i * dim], &y[j * dim]) -
             2 * k(&x[i * dim], &y[j * dim]);
    }
  }
  return sum / (m * m);
}

std::vector<float> Random(int count, float shift, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(shift, 1.0f);
  std::vector<float> v(count);
  for (float& f : v) f = normal(rng);
  return v;
}

TEST(MmdTest, MatchesThePublishedFormula) {
  const int m = 6, frames = 4, dim = 5;
  std::vector<float> x = Random(m * frames * dim, 0.0f, 1);
  std::vector<float> y = Random(m * frames * dim, 0.5f, 2);
  const std::vector<double> h = PublishedBandwidths();
  ASSERT_EQ(h.size(), 14u);
  EXPECT_DOUBLE_EQ(h.front(), 1e-4);
  EXPECT_DOUBLE_EQ(h.back(), 1e9);
  MmdResult a = *MmdA(x, m, y, m, frames, dim, h);
  MmdResult s = *MmdS(x, m, y, m, frames, dim, h);
  std::vector<double> expected_a, expected_s;
  for (double bw : h) {
    double per_frame = 0;
    for (int t = 0; t < frames; ++t) {
      std::vector<float> xt, yt;
      for (int i = 0; i < m; ++i) {
        xt.insert(xt.end(), x.begin() + (i * frames + t) * dim,
                  x.begin() + (i * frames + t + 1) * dim);
        yt.insert(yt.end(), y.begin() + (i * frames + t) * dim,
                  y.begin() + (i * frames + t + 1) * dim);
      }
      per_frame += Direct(xt, yt, m, dim, bw) / frames;
    }
    expected_a.push_back(per_frame);
    expected_s.push_back(Direct(x, y, m, frames * dim, bw));
  }
  for (size_t j = 0; j < h.size(); ++j) {
    EXPECT_NEAR(a.per_bandwidth[j], expected_a[j], 1e-9) << j;
    EXPECT_NEAR(s.per_bandwidth[j], expected_s[j], 1e-9) << j;
  }
  EXPECT_NEAR(a.value, AggregateSweep(expected_a), 1e-9);
  // Identical sets: zero at every bandwidth.
  MmdResult same = *MmdA(x, m, x, m, frames, dim, h);
  EXPECT_NEAR(same.value, 0.0, 1e-12);
  EXPECT_FALSE(MmdA(x, m, y, m - 1, frames, dim, h).ok());
}

TEST(MmdTest, SweepIsTheMeanOfTheRunningMaximum) {
  const std::vector<double> v = {0.1, 0.3, 0.2, 0.5};
  EXPECT_DOUBLE_EQ(AggregateSweep(v), (0.1 + 0.3 + 0.3 + 0.5) / 4);
  EXPECT_DOUBLE_EQ(AggregateSweep(std::vector<double>{-1.0, -2.0}), 0.0);
}

TEST(LengthStatsTest, MeanSpreadAndRange) {
  LengthStats s = ComputeLengthStats({4, 2, 6});
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_NEAR(s.stddev, std::sqrt(8.0 / 3), 1e-12);
  EXPECT_EQ(s.min, 2);
  EXPECT_EQ(s.median, 4);
  EXPECT_EQ(s.max, 6);
}

TEST(SvgPlotTest, LineAndBarCharts) {
  ChartOptions o;
  o.title = "a < b & c";
  o.log_y = true;
  std::string line = LineChartSvg(
      {{"loss", {1, 2, 3}, {100, 10, 1}}, {"kl", {1, 2, 3}, {5, -1, 2}}}, o);
  EXPECT_THAT(line, ::testing::StartsWith("<svg"));
  EXPECT_THAT(line, ::testing::HasSubstr("a &lt; b &amp; c"));
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n') > 5, true);
  EXPECT_THAT(line, ::testing::HasSubstr("<polyline"));
  std::string bars = BarChartSvg(
      {"0 drink", "1 eat"},
      {{"published", {0.2, 0.3}}, {"trained", {0.4, 0.5}}}, ChartOptions{});
  size_t rects = 0;
  for (size_t p = bars.find("<rect x"); p != std::string::npos;
       p = bars.find("<rect x", p + 1)) {
    ++rects;
  }
  EXPECT_EQ(rects, 4u + 1u + 2u);  // bars, frame, legend
  EXPECT_THAT(bars, ::testing::HasSubstr("1 eat"));
}

}  // namespace
}  // namespace mugl
