#include "train/eval_plots.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "train/svg_plot.h"

namespace mugl {

namespace {

const char* const kLossKeys[] = {"loss", "l3d",  "l6d", "leg",
                                 "kl",   "root", "seq"};

// The epochs of a train.jsonl, one JSON object a line (empty lines skipped).
absl::StatusOr<std::vector<nlohmann::json>> ReadLossLog(
    const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::vector<nlohmann::json> epochs;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ":", number, ": not a JSON object"));
    }
    epochs.push_back(std::move(j));
  }
  return epochs;
}

}  // namespace

absl::StatusOr<std::string> LossCurveSvg(const std::string& log_path) {
  absl::StatusOr<std::vector<nlohmann::json>> epochs = ReadLossLog(log_path);
  if (!epochs.ok()) return epochs.status();
  std::vector<LineSeries> series;
  for (const char* k : kLossKeys) {
    LineSeries s;
    s.name = k;
    series.push_back(std::move(s));
  }
  double x = 0;
  for (const nlohmann::json& j : *epochs) {
    // A resumed run appends; plot by epoch when present.
    x = j.contains("epoch") ? j["epoch"].get<double>() + 1 : x + 1;
    for (size_t k = 0; k < series.size(); ++k) {
      if (j.contains(kLossKeys[k]) && j[kLossKeys[k]].is_number()) {
        series[k].x.push_back(x);
        series[k].y.push_back(j[kLossKeys[k]].get<double>());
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

absl::StatusOr<std::string> LossCurvesSvg(const std::vector<LossRun>& runs,
                                          const LossChartOptions& options) {
  std::vector<std::string> terms = options.terms;
  if (terms.empty()) terms = {"loss"};
  for (const std::string& t : terms) {
    if (std::find(std::begin(kLossKeys), std::end(kLossKeys), t) ==
        std::end(kLossKeys)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown loss term '", t, "' (loss, l3d, l6d, leg, kl, root, seq)"));
    }
  }
  static const char* const kDashes[] = {"",    "6,3",  "2,2", "8,3,2,3",
                                        "1,3", "10,4", "4,4"};
  std::vector<LineSeries> series;
  for (size_t r = 0; r < runs.size(); ++r) {
    absl::StatusOr<std::vector<nlohmann::json>> epochs =
        ReadLossLog(runs[r].path);
    if (!epochs.ok()) return epochs.status();
    const std::string name = runs[r].name.empty() ? runs[r].path : runs[r].name;
    const size_t first = series.size();
    for (size_t t = 0; t < terms.size(); ++t) {
      LineSeries s;
      s.name = terms.size() == 1 ? name : absl::StrCat(name, ": ", terms[t]);
      s.color = static_cast<int>(r);
      s.dash = kDashes[t % 7];
      series.push_back(std::move(s));
    }
    double x = 0, minutes = 0;
    for (const nlohmann::json& j : *epochs) {
      if (j.contains("seconds") && j["seconds"].is_number()) {
        minutes += j["seconds"].get<double>() / 60.0;
      }
      x = j.contains("epoch") && j["epoch"].is_number()
              ? j["epoch"].get<double>() + 1
              : x + 1;
      for (size_t t = 0; t < terms.size(); ++t) {
        if (j.contains(terms[t]) && j[terms[t]].is_number()) {
          series[first + t].x.push_back(options.minutes ? minutes : x);
          series[first + t].y.push_back(j[terms[t]].get<double>());
        }
      }
    }
  }
  ChartOptions o;
  o.title = options.minutes ? "Training loss against training time"
                            : "Training loss per epoch";
  o.x_label = options.minutes ? "training time (minutes, cumulative)" : "epoch";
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
