// Small hand-written SVG charts (no plotting dependency): line charts with a
// linear or log y axis, and grouped bar charts. For mugl-eval's loss curve
// and MMD-per-class chart. Pure functions; thread-safe.
#ifndef MUGL_TRAIN_SVG_PLOT_H_
#define MUGL_TRAIN_SVG_PLOT_H_

#include <string>
#include <vector>

namespace mugl {

struct ChartOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 960;
  int height = 440;
  bool log_y = false;  // values <= 0 are left out of a log chart
};

struct LineSeries {
  std::string name;
  std::vector<double> x, y;
  int color = -1;    // palette index; -1: the series' own index
  std::string dash;  // SVG stroke-dasharray, e.g. "6,3"; empty: solid
};

// One polyline per series, with a legend (a short stroke in each series'
// colour and dash). Non-finite points are skipped.
std::string LineChartSvg(const std::vector<LineSeries>& series,
                         const ChartOptions& options);

struct BarSeries {
  std::string name;
  std::vector<double> values;  // one per category
};

// For each category, one bar per series side by side; category labels are
// drawn rotated under the axis.
std::string BarChartSvg(const std::vector<std::string>& categories,
                        const std::vector<BarSeries>& series,
                        const ChartOptions& options);

// Escapes &, <, >, " for SVG text.
std::string SvgEscape(const std::string& text);

}  // namespace mugl

#endif  // MUGL_TRAIN_SVG_PLOT_H_
