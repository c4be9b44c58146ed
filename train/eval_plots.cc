#include "train/eval_plots.h"

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "train/svg_plot.h"

namespace mugl {

absl::StatusOr<std::string> LossCurveSvg(const std::string& log_path) {
  std::ifstream in(log_path);
  if (!in) return absl::NotFoundError(absl::StrCat(log_path, ": cannot open"));
  const char* const keys[] = {"loss", "l3d", "l6d", "leg", "kl", "root", "seq"};
  std::vector<LineSeries> series;
  for (const char* k : keys) series.push_back({k, {}, {}});
  std::string line;
  int number = 0;
  double x = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      return absl::InvalidArgumentError(
          absl::StrCat(log_path, ":", number, ": not a JSON object"));
    }
    // A resumed run appends; plot by epoch when present.
    x = j.contains("epoch") ? j["epoch"].get<double>() + 1 : x + 1;
    for (size_t k = 0; k < series.size(); ++k) {
      if (j.contains(keys[k]) && j[keys[k]].is_number()) {
        series[k].x.push_back(x);
        series[k].y.push_back(j[keys[k]].get<double>());
      }
    }
  }
  ChartOptions o;
  o.title = absl::StrCat("Training loss per epoch (", log_path, ")");
  o.x_label = "epoch";
  o.y_label = "mean over the epoch (log scale)";
  o.log_y = true;
  return LineChartSvg(series, o);
}

std::string MmdPerClassSvg(const std::vector<EvalReport>& reports,
                           const std::vector<std::string>& names,
                           bool sequence) {
  std::map<int, std::string> labels;
  for (const EvalReport& r : reports) {
    for (const ClassEval& e : r.classes) {
      labels[e.class_id] = absl::StrCat(e.class_id, " ", e.name);
    }
  }
  std::vector<std::string> categories;
  std::map<int, size_t> slot;
  for (const auto& [id, label] : labels) {
    slot[id] = categories.size();
    categories.push_back(label);
  }
  std::vector<BarSeries> series;
  for (size_t k = 0; k < reports.size(); ++k) {
    BarSeries s;
    s.name = k < names.size() ? names[k] : reports[k].model_version;
    s.values.assign(categories.size(), std::nan(""));
    for (const ClassEval& e : reports[k].classes) {
      s.values[slot[e.class_id]] = sequence ? e.mmd_s : e.mmd_a;
    }
    series.push_back(std::move(s));
  }
  ChartOptions o;
  o.title = sequence ? "MMD-S per class (lower is better)"
                     : "MMD-A per class (lower is better)";
  o.x_label = "class";
  o.y_label = sequence ? "MMD-S" : "MMD-A";
  o.width = std::max(960, 200 + static_cast<int>(categories.size()) * 14);
  o.height = 520;
  return BarChartSvg(categories, series, o);
}

}  // namespace mugl
