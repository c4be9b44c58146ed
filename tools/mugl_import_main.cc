// mugl-import: turns the published MUGL release (model_199.pt in PyTorch's
// legacy or zip format, skeleton.npy, viewpoint.npy, classes-ntu.tsv) into a
// native, self-describing, checksummed checkpoint that the server loads.
#include <cstdio>
#include <iostream>

#include "CLI/CLI.hpp"
#include "model/checkpoint.h"
#include "model/importer.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Imports the published MUGL weights into a native checkpoint (.mugl)."};
  std::string release_dir;
  mugl::ImportSources sources;
  std::string output;
  bool verify = true;
  app.add_option("--release", release_dir,
                 "Folder of the published release (model_199.pt, "
                 "skeleton.npy, viewpoint.npy, classes-ntu.tsv)");
  app.add_option("--weights", sources.weights_path,
                 "The state dict (legacy or zip torch.save); overrides "
                 "--release");
  app.add_option("--skeleton", sources.skeleton_path, "Rest pose .npy (24, 3)");
  app.add_option("--viewpoints", sources.viewpoint_path,
                 "Viewpoints .npy (cameras, frames, 288)");
  app.add_option("--classes", sources.classes_path, "classes-ntu.tsv");
  app.add_option("--model-version", sources.model_version,
                 "Version string served with every motion")
      ->capture_default_str();
  app.add_option("--length-threshold", sources.length_threshold,
                 "Length-curve threshold")
      ->capture_default_str();
  app.add_option("--out,-o", output, "Native checkpoint to write")->required();
  app.add_flag("!--no-verify", verify,
               "Skip reading the written file back and checking it");
  CLI11_PARSE(app, argc, argv);

  if (!release_dir.empty()) {
    mugl::ImportSources defaults = mugl::SourcesInDirectory(release_dir);
    if (sources.weights_path.empty())
      sources.weights_path = defaults.weights_path;
    if (sources.skeleton_path.empty())
      sources.skeleton_path = defaults.skeleton_path;
    if (sources.viewpoint_path.empty())
      sources.viewpoint_path = defaults.viewpoint_path;
    if (sources.classes_path.empty())
      sources.classes_path = defaults.classes_path;
  }
  if (sources.weights_path.empty() || sources.skeleton_path.empty() ||
      sources.viewpoint_path.empty() || sources.classes_path.empty()) {
    std::cerr << "mugl-import: give --release DIR, or all of --weights, "
                 "--skeleton, --viewpoints and --classes\n";
    return 2;
  }

  auto checkpoint = mugl::ImportPublished(sources);
  if (!checkpoint.ok()) {
    std::cerr << "mugl-import: " << checkpoint.status() << "\n";
    return 1;
  }
  if (absl::Status s = mugl::WriteCheckpoint(output, *checkpoint); !s.ok()) {
    std::cerr << "mugl-import: writing " << output << ": " << s << "\n";
    return 1;
  }
  if (verify) {
    auto summary = mugl::InspectCheckpoint(output);
    if (!summary.ok()) {
      std::cerr << "mugl-import: the written file does not verify: "
                << summary.status() << "\n";
      return 1;
    }
    std::cout << "wrote " << output << "\n  model_version "
              << summary->manifest.model_version << "\n  parameters "
              << summary->num_parameters << "\n  content_sha256 "
              << summary->content_sha256 << "\n  source_sha256 "
              << summary->manifest.provenance.source_sha256 << "\n";
  } else {
    std::cout << "wrote " << output << "\n";
  }
  return 0;
}
