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

// 1-D, m = n = 2, h = 1: x = {0, 1}, y = {0, 2}. Squared distances: within
// x 1, within y 4; across 0, 4, 1, 1.
TEST(MmdTest, UnbiasedHandComputed) {
  const std::vector<float> x = {0, 1}, y = {0, 2};
  const double e1 = std::exp(-1.0), e4 = std::exp(-4.0);
  const double kxy = (1 + e4 + 2 * e1) / 4;
  // Biased: all four pairs of each set, the diagonal's 1s included.
  const double biased = (2 + 2 * e1) / 4 + (2 + 2 * e4) / 4 - 2 * kxy;
  // Unbiased: the one off-diagonal pair of each set (counted twice / 2).
  const double unbiased = e1 + e4 - 2 * kxy;
  EXPECT_NEAR(biased, 0.5 - 0.5 * e1, 1e-15);
  EXPECT_NEAR(unbiased, 0.5 * e4 - 0.5, 1e-15);  // negative
  MmdResult s = *MmdS(x, 2, y, 2, 1, 1, {1.0});
  EXPECT_NEAR(s.per_bandwidth[0], biased, 1e-12);
  EXPECT_NEAR(s.per_bandwidth_unbiased[0], unbiased, 1e-12);
  EXPECT_NEAR(s.value, biased, 1e-12);
  // A negative value does not raise the running maximum from its start, 0.
  EXPECT_EQ(s.value_unbiased, 0.0);
  // MMD-A of one frame is the same number.
  MmdResult a = *MmdA(x, 2, y, 2, 1, 1, {1.0});
  EXPECT_NEAR(a.per_bandwidth_unbiased[0], unbiased, 1e-12);
  // Fewer than two samples: undefined.
  MmdResult one =
      *MmdS(std::vector<float>{0}, 1, std::vector<float>{2}, 1, 1, 1, {1.0});
  EXPECT_TRUE(std::isnan(one.per_bandwidth_unbiased[0]));
  EXPECT_TRUE(std::isnan(one.value_unbiased));
}

// Two samples of one distribution: at the small bandwidths the biased
// estimator sits on its 2/n floor and the unbiased one at 0; over the sweep
// the unbiased value stays near 0.
TEST(MmdTest, UnbiasedIsAboutZeroForOneDistribution) {
  const int n = 40, frames = 3, dim = 6;
  std::vector<float> x = Random(n * frames * dim, 0.0f, 3);
  std::vector<float> y = Random(n * frames * dim, 0.0f, 4);
  const std::vector<double> h = PublishedBandwidths();
  for (bool sequence : {false, true}) {
    MmdResult r = sequence ? *MmdS(x, n, y, n, frames, dim, h)
                           : *MmdA(x, n, y, n, frames, dim, h);
    EXPECT_NEAR(r.per_bandwidth[0], 2.0 / n, 1e-9) << sequence;
    EXPECT_NEAR(r.per_bandwidth_unbiased[0], 0.0, 1e-9) << sequence;
    for (size_t j = 0; j < h.size(); ++j) {
      EXPECT_LT(std::abs(r.per_bandwidth_unbiased[j]), 0.02) << j;
      // The estimators differ by the diagonal's share, always >= 0 here.
      EXPECT_GE(r.per_bandwidth[j], r.per_bandwidth_unbiased[j] - 1e-12);
    }
    EXPECT_GT(r.value, 1.0 / n) << sequence;
    EXPECT_LT(r.value_unbiased, 0.02) << sequence;
    EXPECT_GE(r.value_unbiased, 0.0) << sequence;
  }
  // Shifted: both see the difference.
  std::vector<float> z = Random(n * frames * dim, 1.0f, 5);
  MmdResult far = *MmdA(x, n, z, n, frames, dim, h);
  EXPECT_GT(far.value_unbiased, 0.1);
}

TEST(EvalSummaryTest, GroupsByPeopleAndRatios) {
  auto cls = [](int id, int people, double a, double au) {
    ClassEval e;
    e.class_id = id;
    e.num_people = people;
    e.mmd_a = a;
    e.mmd_s = a / 2;
    e.mmd_a_unbiased = au;
    e.mmd_s_unbiased = au / 2;
    return e;
  };
  std::vector<ClassEval> classes = {cls(0, 1, 0.2, 0.1), cls(1, 1, 0.4, 0.3),
                                    cls(50, 2, 0.6, std::nan(""))};
  MmdSummary all = SummarizeClasses(classes, 0);
  MmdSummary one = SummarizeClasses(classes, 1);
  MmdSummary two = SummarizeClasses(classes, 2);
  EXPECT_EQ(all.classes, 3);
  EXPECT_EQ(one.classes, 2);
  EXPECT_EQ(two.classes, 1);
  EXPECT_NEAR(all.mmd_a_mean, 0.4, 1e-12);
  EXPECT_NEAR(one.mmd_a_mean, 0.3, 1e-12);
  EXPECT_NEAR(one.mmd_a_std, 0.1, 1e-12);
  EXPECT_NEAR(one.mmd_s_unbiased_mean, 0.1, 1e-12);
  EXPECT_NEAR(all.mmd_a_unbiased_mean, 0.2, 1e-12);  // the NaN left out
  EXPECT_EQ(two.mmd_a_unbiased_mean, 0.0);
  EvalReport a, b;
  a.classes = classes;
  a.overall = all;
  a.one_person = one;
  a.two_person = two;
  b = a;
  b.overall.mmd_a_mean *= 3;
  b.one_person.mmd_s_unbiased_mean *= 2;
  nlohmann::json q = EvalRatioJson(b, a);
  EXPECT_NEAR(q["mmd_a"].get<double>(), 3.0, 1e-12);
  EXPECT_NEAR(q["one_person"]["mmd_s_unbiased"].get<double>(), 2.0, 1e-12);
  EXPECT_TRUE(q["two_person"]["mmd_a_unbiased"].is_null());  // 0 / 0
  std::string table = EvalComparisonTable({a, b}, {"first", "second"});
  EXPECT_THAT(table, ::testing::HasSubstr("(b)/(a)"));
  EXPECT_THAT(table, ::testing::HasSubstr("one-person (2)"));
  EXPECT_THAT(table, ::testing::HasSubstr("two-person (1)"));
  EXPECT_THAT(table, ::testing::HasSubstr("3.00"));
  nlohmann::json j = EvalReportToJson(a);
  EXPECT_EQ(j["one_person"]["classes"], 2);
  EXPECT_TRUE(j["classes"][2]["mmd_a_unbiased"].is_null());
  EXPECT_NEAR(j["mmd_a_unbiased"]["mean"].get<double>(), 0.2, 1e-12);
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
  std::string line = LineChartSvg({{"loss", {1, 2, 3}, {100, 10, 1}, -1, ""},
                                   {"kl", {1, 2, 3}, {5, -1, 2}, -1, ""}},
                                  o);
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
