// mugl-eval: MMD-A and MMD-S (the published metric's definition and
// bandwidth sweep) of one or more checkpoints against held-out data, per
// class and overall, with length statistics; a table on stdout or --json
// (--json-out FILE: the table on stdout and the JSON in FILE, one evaluation);
// optional SVG charts (MMD per class, and a training run's loss curve).
//
//   mugl-eval --checkpoint runs/a/final.mugl --data d.heldout.h5
//   mugl-eval --checkpoint A --checkpoint B --name published --name trained
//       --data d.heldout.h5 --json --svg-mmd mmd.svg
//   mugl-eval --loss-log runs/a/train.jsonl --svg-loss loss.svg
//   mugl-eval --loss-log a/train.jsonl --loss-name a --loss-log b/train.jsonl
//       --loss-name b --loss-x minutes --loss-terms loss,l3d --svg-loss c.svg
#include <iostream>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "model/generator.h"
#include "motion/file_io.h"
#include "train/dataset.h"
#include "train/eval.h"
#include "train/eval_plots.h"

namespace {

int Fail(const std::string& what, const absl::Status& status) {
  std::cerr << "mugl-eval: " << what << ": " << status.message() << "\n";
  return 1;
}

// Writes a chart or the JSON through WriteFileAtomically, so that an
// interrupted run leaves the previous file or none, never half of one.
// Returns the exit code: 0, or 1 with "mugl-eval: cannot write PATH: why".
int WriteOutput(const std::string& path, const std::string& text) {
  const absl::Status written = mugl::WriteFileAtomically(path, text);
  if (written.ok()) return 0;
  std::cerr << "mugl-eval: " << written.message() << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Evaluates MUGL checkpoints against held-out data: MMD-A, MMD-S and "
      "lengths per class (see docs/training.md)."};
  std::vector<std::string> checkpoints, names;
  std::string data_path, svg_mmd, svg_mmd_s, svg_loss, json_out,
      loss_x = "epoch";
  std::vector<std::string> loss_logs, loss_names, loss_terms;
  bool json = false;
  int threads = 2;
  mugl::EvalOptions options;
  app.add_option("--checkpoint,-c", checkpoints,
                 "Checkpoint to evaluate (repeat for several)");
  app.add_option("--name", names, "Display name of each checkpoint, in order");
  app.add_option("--data", data_path, "Held-out data (HDF5)");
  app.add_option("--seed", options.seed,
                 "Seed of the generated motions (use another than the data's)")
      ->capture_default_str();
  app.add_option("--viewpoint", options.viewpoint, "Camera of the generations")
      ->capture_default_str();
  app.add_option("--max-per-class", options.max_per_class,
                 "At most this many held-out samples per class (0: all)")
      ->capture_default_str();
  app.add_option("--classes", options.classes, "Only these classes")
      ->delimiter(',');
  app.add_option("--threads", threads, "Threads")->capture_default_str();
  app.add_flag("--json", json, "JSON on stdout instead of the table");
  app.add_option("--json-out", json_out,
                 "Also write the JSON of --json to this file (the table stays "
                 "on stdout)");
  app.add_option("--svg-mmd", svg_mmd, "Write an MMD-A-per-class chart here");
  app.add_option("--svg-mmd-s", svg_mmd_s,
                 "Write an MMD-S-per-class chart here");
  CLI::Option* loss_log_option = app.add_option(
      "--loss-log", loss_logs, "A run's train.jsonl (repeat for several runs)");
  CLI::Option* loss_name_option =
      app.add_option("--loss-name", loss_names,
                     "Legend name of the --loss-log just before it");
  app.add_option("--loss-terms", loss_terms,
                 "Loss terms to draw for each run (loss,l3d,l6d,leg,kl,root,"
                 "seq; default loss; one run without this option and the two "
                 "below: every term, as before)")
      ->delimiter(',');
  app.add_option("--loss-x", loss_x,
                 "x axis of --svg-loss: epoch, or minutes of training "
                 "(cumulative 'seconds' of the log)")
      ->check(CLI::IsMember({"epoch", "minutes"}))
      ->capture_default_str();
  app.add_option("--svg-loss", svg_loss,
                 "Write the loss curves of the --loss-log runs here");
  CLI11_PARSE(app, argc, argv);

  // Each --loss-name names the --loss-log given just before it.
  std::vector<mugl::LossRun> runs;
  {
    size_t log_i = 0, name_i = 0;
    bool named = false;
    for (const CLI::Option* opt : app.parse_order()) {
      if (opt == loss_log_option) {
        runs.push_back({loss_logs[log_i++], ""});
        named = false;
      } else if (opt == loss_name_option) {
        if (runs.empty() || named) {
          return Fail("--loss-name",
                      absl::InvalidArgumentError("must follow a --loss-log"));
        }
        runs.back().name = loss_names[name_i++];
        named = true;
      }
    }
  }

  if (!svg_loss.empty()) {
    if (runs.empty()) {
      return Fail("--svg-loss", absl::InvalidArgumentError("needs --loss-log"));
    }
    const bool as_before = runs.size() == 1 && runs[0].name.empty() &&
                           loss_terms.empty() && loss_x == "epoch";
    mugl::LossChartOptions chart;
    chart.terms = loss_terms;
    chart.minutes = loss_x == "minutes";
    absl::StatusOr<std::string> svg = as_before
                                          ? mugl::LossCurveSvg(runs[0].path)
                                          : mugl::LossCurvesSvg(runs, chart);
    if (!svg.ok()) return Fail("--svg-loss", svg.status());
    if (WriteOutput(svg_loss, *svg) != 0) return 1;
    std::cerr << "mugl-eval: wrote " << svg_loss << "\n";
  }
  if (checkpoints.empty()) {
    if (svg_loss.empty()) {
      return Fail("--checkpoint", absl::InvalidArgumentError("required"));
    }
    return 0;
  }
  if (data_path.empty()) {
    return Fail("--data", absl::InvalidArgumentError("required"));
  }
  absl::StatusOr<mugl::MotionDataset> data = mugl::ReadMotionDataset(data_path);
  if (!data.ok()) return Fail(data_path, data.status());

  std::vector<std::string> display;
  for (size_t k = 0; k < checkpoints.size(); ++k) {
    display.push_back(k < names.size() ? names[k] : checkpoints[k]);
  }
  std::vector<mugl::EvalReport> reports;
  nlohmann::json out = nlohmann::json::array();
  for (size_t k = 0; k < checkpoints.size(); ++k) {
    mugl::GeneratorOptions generator_options;
    generator_options.num_threads = threads;
    auto generator = mugl::Generator::Load(checkpoints[k], generator_options);
    if (!generator.ok()) return Fail(checkpoints[k], generator.status());
    absl::StatusOr<mugl::EvalReport> report =
        mugl::Evaluate(**generator, *data, options);
    if (!report.ok()) return Fail(checkpoints[k], report.status());
    const std::string& name = display[k];
    if (json || !json_out.empty()) {
      nlohmann::json j = mugl::EvalReportToJson(*report);
      j["name"] = name;
      j["checkpoint"] = checkpoints[k];
      if (k > 0) j["ratio_to_first"] = mugl::EvalRatioJson(*report, reports[0]);
      out.push_back(j);
    }
    if (!json) {
      std::cout << "== " << name << " (" << report->model_version << ")\n"
                << mugl::EvalReportTable(*report) << "\n";
    }
    reports.push_back(*std::move(report));
  }
  const std::string json_text =
      out.empty() ? ""
                  : (checkpoints.size() == 1 ? out[0] : out).dump(2) + "\n";
  if (json) {
    std::cout << json_text;
  } else if (reports.size() > 1) {
    std::cout << mugl::EvalComparisonTable(reports, display);
  }
  if (!json_out.empty() && WriteOutput(json_out, json_text) != 0) return 1;
  if (!svg_mmd.empty() &&
      WriteOutput(svg_mmd, mugl::MmdPerClassSvg(reports, display, false)) !=
          0) {
    return 1;
  }
  if (!svg_mmd_s.empty() &&
      WriteOutput(svg_mmd_s, mugl::MmdPerClassSvg(reports, display, true)) !=
          0) {
    return 1;
  }
  return 0;
}
