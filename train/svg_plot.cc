#include "train/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace mugl {
namespace {

const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                               "#9467bd", "#8c564b", "#e377c2", "#17becf"};

constexpr int kLeft = 80, kRight = 180, kTop = 40;

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double Map(double v, double pixel_lo, double pixel_hi) const {
    double a = log ? std::log10(v) : v;
    double l = log ? std::log10(lo) : lo, h = log ? std::log10(hi) : hi;
    if (h <= l) h = l + 1;
    return pixel_lo + (a - l) / (h - l) * (pixel_hi - pixel_lo);
  }
};

// Rounds [lo, hi] out to "nice" bounds and returns tick values.
std::vector<double> Ticks(Axis* axis) {
  std::vector<double> ticks;
  if (axis->log) {
    const double l = std::floor(std::log10(axis->lo));
    const double h = std::ceil(std::log10(axis->hi));
    axis->lo = std::pow(10.0, l);
    axis->hi = std::pow(10.0, std::max(h, l + 1));
    for (double e = l; e <= std::max(h, l + 1); e += 1) {
      ticks.push_back(std::pow(10.0, e));
    }
    return ticks;
  }
  double span = axis->hi - axis->lo;
  if (span <= 0) span = std::max(1e-12, std::abs(axis->hi));
  const double raw = span / 6;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  }
  axis->lo = std::floor(axis->lo / step) * step;
  axis->hi = std::ceil(axis->hi / step) * step;
  if (axis->hi <= axis->lo) axis->hi = axis->lo + step;
  for (double v = axis->lo; v <= axis->hi + step * 1e-6; v += step) {
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return ticks;
}

std::string Number(double v) { return absl::StrFormat("%g", v); }

std::string Header(const ChartOptions& o) {
  return absl::StrFormat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
      "viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n"
      "<text x=\"%d\" y=\"24\" font-size=\"16\" "
      "font-weight=\"bold\">%s</text>\n",
      o.width, o.height, o.width, o.height, kLeft, SvgEscape(o.title));
}

// Frame, y ticks with grid lines, axis labels.
std::string Frame(const ChartOptions& o, const Axis& y,
                  const std::vector<double>& ticks, int bottom) {
  const int right = o.width - kRight;
  std::string s;
  for (double t : ticks) {
    const double py = y.Map(t, bottom, kTop);
    absl::StrAppendFormat(
        &s,
        "<line x1=\"%d\" y1=\"%.1f\" x2=\"%d\" y2=\"%.1f\" stroke=\"#ddd\"/>\n"
        "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n",
        kLeft, py, right, py, kLeft - 6, py + 4, Number(t));
  }
  absl::StrAppendFormat(
      &s,
      "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"none\" "
      "stroke=\"#333\"/>\n"
      "<text x=\"%d\" y=\"%d\" transform=\"rotate(-90 %d %d)\" "
      "text-anchor=\"middle\">%s</text>\n",
      kLeft, kTop, right - kLeft, bottom - kTop, 18, (kTop + bottom) / 2, 18,
      (kTop + bottom) / 2, SvgEscape(o.y_label));
  return s;
}

std::string Legend(const ChartOptions& o,
                   const std::vector<std::string>& names) {
  std::string s;
  const int x = o.width - kRight + 14;
  for (size_t i = 0; i < names.size(); ++i) {
    const int y = kTop + 10 + static_cast<int>(i) * 20;
    absl::StrAppendFormat(
        &s,
        "<rect x=\"%d\" y=\"%d\" width=\"14\" height=\"10\" fill=\"%s\"/>\n"
        "<text x=\"%d\" y=\"%d\">%s</text>\n",
        x, y - 9, kColors[i % 8], x + 20, y, SvgEscape(names[i]));
  }
  return s;
}

}  // namespace

std::string SvgEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string LineChartSvg(const std::vector<LineSeries>& series,
                         const ChartOptions& o) {
  const int bottom = o.height - 50;
  const int right = o.width - kRight;
  auto usable = [&](double y) {
    return std::isfinite(y) && (!o.log_y || y > 0);
  };
  Axis x, y;
  y.log = o.log_y;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  for (const LineSeries& s : series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!usable(s.y[i]) || !std::isfinite(s.x[i])) continue;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]);
      ymax = std::max(ymax, s.y[i]);
    }
  }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1, ymin = 1, ymax = 10;
  x.lo = xmin;
  x.hi = xmax > xmin ? xmax : xmin + 1;
  y.lo = ymin;
  y.hi = ymax > ymin ? ymax : ymin * 2 + 1;
  if (!o.log_y) y.lo = std::min(0.0, y.lo);
  const std::vector<double> yticks = Ticks(&y);
  const std::vector<double> xticks = Ticks(&x);
  std::string svg = Header(o) + Frame(o, y, yticks, bottom);
  for (double t : xticks) {
    const double px = x.Map(t, kLeft, right);
    absl::StrAppendFormat(&svg,
                          "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%s"
                          "</text>\n",
                          px, bottom + 16, Number(t));
  }
  absl::StrAppendFormat(
      &svg, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">%s</text>\n",
      (kLeft + right) / 2, bottom + 36, SvgEscape(o.x_label));
  std::string legend;
  for (size_t k = 0; k < series.size(); ++k) {
    const LineSeries& s = series[k];
    const char* color = kColors[(s.color >= 0 ? s.color : k) % 8];
    const std::string dash =
        s.dash.empty()
            ? std::string()
            : absl::StrCat(" stroke-dasharray=\"", SvgEscape(s.dash), "\"");
    const int ly = kTop + 10 + static_cast<int>(k) * 20;
    const int lx = o.width - kRight + 14;
    absl::StrAppendFormat(&legend,
                          "<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" "
                          "stroke=\"%s\" stroke-width=\"2.5\"%s/>\n"
                          "<text x=\"%d\" y=\"%d\">%s</text>\n",
                          lx, ly - 4, lx + 16, ly - 4, color, dash, lx + 22, ly,
                          SvgEscape(s.name));
    std::string points;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!usable(s.y[i]) || !std::isfinite(s.x[i])) continue;
      absl::StrAppendFormat(&points, "%.1f,%.1f ", x.Map(s.x[i], kLeft, right),
                            y.Map(s.y[i], bottom, kTop));
    }
    absl::StrAppendFormat(&svg,
                          "<polyline fill=\"none\" stroke=\"%s\"%s "
                          "stroke-width=\"1.8\" points=\"%s\"/>\n",
                          color, dash, points);
  }
  return svg + legend + "</svg>\n";
}

std::string BarChartSvg(const std::vector<std::string>& categories,
                        const std::vector<BarSeries>& series,
                        const ChartOptions& o) {
  const int bottom = o.height - 110;
  const int right = o.width - kRight;
  Axis y;
  y.log = o.log_y;
  double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
  for (const BarSeries& s : series) {
    for (double v : s.values) {
      if (!std::isfinite(v) || (o.log_y && v <= 0)) continue;
      ymin = std::min(ymin, v);
      ymax = std::max(ymax, v);
    }
  }
  if (!std::isfinite(ymin)) ymin = 1, ymax = 10;
  y.lo = o.log_y ? ymin : std::min(0.0, ymin);
  y.hi = ymax > y.lo ? ymax : y.lo + 1;
  const std::vector<double> ticks = Ticks(&y);
  std::string svg = Header(o) + Frame(o, y, ticks, bottom);
  const size_t n = std::max<size_t>(1, categories.size());
  const double group = static_cast<double>(right - kLeft) / n;
  const double bar = group * 0.8 / std::max<size_t>(1, series.size());
  const double base = o.log_y ? bottom : y.Map(0.0, bottom, kTop);
  std::vector<std::string> names;
  for (size_t k = 0; k < series.size(); ++k) {
    names.push_back(series[k].name);
    for (size_t i = 0; i < series[k].values.size() && i < n; ++i) {
      const double v = series[k].values[i];
      if (!std::isfinite(v) || (o.log_y && v <= 0)) continue;
      const double top = y.Map(v, bottom, kTop);
      const double px = kLeft + i * group + group * 0.1 + k * bar;
      absl::StrAppendFormat(
          &svg,
          "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
          "fill=\"%s\"><title>%s: %s %g</title></rect>\n",
          px, std::min(top, base), std::max(0.5, bar - 0.3),
          std::abs(base - top), kColors[k % 8], SvgEscape(categories[i]),
          SvgEscape(series[k].name), v);
    }
  }
  const int label_every =
      std::max(1, static_cast<int>(std::ceil(9.0 / std::max(1.0, group))));
  for (size_t i = 0; i < categories.size(); i += label_every) {
    const double px = kLeft + (i + 0.5) * group;
    absl::StrAppendFormat(
        &svg,
        "<text x=\"%.1f\" y=\"%d\" font-size=\"9\" text-anchor=\"end\" "
        "transform=\"rotate(-60 %.1f %d)\">%s</text>\n",
        px, bottom + 10, px, bottom + 10, SvgEscape(categories[i]));
  }
  absl::StrAppendFormat(
      &svg, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">%s</text>\n",
      (kLeft + right) / 2, o.height - 6, SvgEscape(o.x_label));
  return svg + Legend(o, names) + "</svg>\n";
}

}  // namespace mugl
