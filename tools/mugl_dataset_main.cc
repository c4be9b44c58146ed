// mugl-dataset: converts SMPL-X motion files (AMASS's layout, or ours from
// `--format smplx`) listed in a manifest into a training data file in the
// published HDF5 layout, for mugl-train (docs/training.md, "Training on your
// own SMPL-X motion"):
//
//   mugl-dataset --manifest motions.tsv --checkpoint C.mugl
//       --body-model SMPLX_NEUTRAL.npz --out data.h5
//       [--held-out-fraction 0.2 --seed 1] [--place-at x,y,z] [--up z|y]
//
// The checkpoint gives the class names, each class's number of people and
// the frame rate; the body model gives J(betas) for files without
// mugl_rest_joints. Nothing is written unless every sample converts.
#include <array>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "model/checkpoint.h"
#include "motion/body/body_model.h"
#include "train/smplx_dataset.h"
#include "train/smplx_manifest.h"

namespace {

int Fail(const std::string& what, const absl::Status& status) {
  std::cerr << "mugl-dataset: " << (what.empty() ? "" : what + ": ")
            << status.message() << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Converts SMPL-X motion files (.npz, AMASS layout) listed in a "
      "manifest into MUGL training data (HDF5)."};
  std::string manifest_path, checkpoint_path, body_model_path, out_path;
  std::string place_text, up_name = "z", curve_name = "l-minus-1";
  mugl::SmplxDatasetOptions options;
  app.add_option("--manifest,-m", manifest_path,
                 "Samples, one a line: class<TAB>person1.npz[<TAB>person2.npz"
                 "[<TAB>start_s[<TAB>end_s]]], paths relative to the "
                 "manifest's folder")
      ->required();
  app.add_option("--checkpoint,-c", checkpoint_path,
                 "Checkpoint whose classes (names, people) and frame rate "
                 "the data is for")
      ->required();
  app.add_option("--body-model", body_model_path,
                 "SMPL-X model (SMPLX_NEUTRAL.npz): J(betas) for files "
                 "without mugl_rest_joints");
  app.add_option("--out,-o", out_path,
                 "Output .h5; with --held-out-fraction F > 0, OUT.train.h5 "
                 "and OUT.heldout.h5")
      ->required();
  app.add_option("--held-out-fraction", options.held_out_fraction,
                 "Fraction of each class held out, chosen by a shuffle keyed "
                 "by (seed, class)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--seed", options.seed, "Seed of the held-out shuffle")
      ->capture_default_str();
  app.add_option("--place-at", place_text,
                 "x,y,z: camera-frame point (metres) where person 1's first "
                 "root joint goes, for files without mugl_metadata's "
                 "camera_centre (default: the distilled data's typical "
                 "position, one for one-person and one for two-person "
                 "classes)");
  app.add_option("--up", up_name,
                 "Up axis of files whose mugl_metadata does not say: z "
                 "(AMASS) or y (SMPL-X's own)")
      ->capture_default_str()
      ->check(CLI::IsMember({"z", "y"}));
  app.add_option("--seq-curve", curve_name,
                 "Target length curve, l-minus-1 (n/(L-1)) or l (n/L), as "
                 "mugl-sample --dataset")
      ->capture_default_str()
      ->check(CLI::IsMember({"l-minus-1", "l"}));
  CLI11_PARSE(app, argc, argv);

  options.default_up =
      up_name == "y" ? mugl::SmplxFileUp::kY : mugl::SmplxFileUp::kZ;
  options.curve = curve_name == "l" ? mugl::SeqCurve::kOverLength
                                    : mugl::SeqCurve::kOverLengthMinusOne;
  if (!place_text.empty()) {
    std::vector<std::string> parts = absl::StrSplit(place_text, ',');
    std::array<double, 3> place{};
    bool ok = parts.size() == 3;
    for (size_t a = 0; ok && a < 3; ++a) {
      ok = absl::SimpleAtod(parts[a], &place[a]) && std::isfinite(place[a]);
    }
    if (!ok) {
      return Fail("--place-at", absl::InvalidArgumentError(
                                    "want three numbers x,y,z (metres)"));
    }
    options.place_at = place;
  }

  absl::StatusOr<mugl::CheckpointSummary> checkpoint =
      mugl::InspectCheckpoint(checkpoint_path);
  if (!checkpoint.ok()) return Fail(checkpoint_path, checkpoint.status());
  std::optional<mugl::SmplxBodyModel> body_model;
  if (!body_model_path.empty()) {
    absl::StatusOr<mugl::SmplxBodyModel> read =
        mugl::ReadSmplxBodyModel(body_model_path);
    if (!read.ok()) return Fail("--body-model", read.status());
    body_model = std::move(*read);
  }
  absl::StatusOr<std::vector<mugl::SmplxManifestEntry>> entries =
      mugl::ReadSmplxManifest(manifest_path);
  if (!entries.ok()) return Fail("", entries.status());
  absl::StatusOr<mugl::SmplxDatasetParts> parts = mugl::BuildSmplxDataset(
      *entries, manifest_path,
      mugl::SmplxTargetFromManifest(checkpoint->manifest),
      body_model ? &*body_model : nullptr, options);
  if (!parts.ok()) return Fail("", parts.status());
  const bool split = options.held_out_fraction > 0;
  absl::StatusOr<std::vector<std::string>> written =
      mugl::WriteSmplxDataset(out_path, *parts, split);
  if (!written.ok()) return Fail("writing", written.status());
  for (size_t i = 0; i < written->size(); ++i) {
    const int64_t n = i == 0 ? parts->train.size : parts->held_out.size;
    std::cout << (*written)[i] << " (" << n << " samples)\n";
  }
  return 0;
}
