// mugl-sample: generates motions from a native checkpoint without a server,
// or decodes latents given in a .npy file, or composes a timeline of action
// segments (model/timeline_generator.h), and writes them with the same
// exporters as mugl-client (JSON, NPY, BVH, HTML, glTF, SMPL-X). For
// scripting and for checking the port.
//
//   mugl-sample --checkpoint weights/mugl-official-199.mugl
//       --class hugging --count 4 --seed 7 --format json --out out/
//   mugl-sample --checkpoint C --latents z.npy --class 3 --format npy --out o/
//   mugl-sample --checkpoint C --segment "walking towards:4s" --segment
//       "shaking hands" --segment hugging:3s --seed 7 --format glb --out o/
//       # one timeline (docs/timelines.md), as `mugl-client timeline` writes
//   mugl-sample --checkpoint C --dataset data.h5 --per-class 50 --seed 1
//       --held-out-fraction 0.2     # writes data.train.h5, data.heldout.h5
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/timeline_generator.h"
#include "motion/body/body_model.h"
#include "motion/class_lookup.h"
#include "motion/export/export_body.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/export/timeline_files.h"
#include "motion/npy.h"
#include "motion/timeline/segment_text.h"
#include "motion/timeline/timeline_spec.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"

namespace {

int Fail(const std::string& what, const absl::Status& status) {
  std::cerr << "mugl-sample: " << (what.empty() ? "" : what + ": ")
            << status.message() << "\n";
  return 1;
}

// OUT.h5 -> OUT.<part>.h5 (OUT.<part>.h5 for names without .h5 too).
std::string PartPath(const std::string& path, const std::string& part) {
  std::string stem = path;
  if (stem.size() > 3 && stem.compare(stem.size() - 3, 3, ".h5") == 0) {
    stem.resize(stem.size() - 3);
  }
  return stem + "." + part + ".h5";
}

// --dataset: a training file (and a held-out file) in the published layout.
int WriteDatasetFiles(const mugl::Generator& generator,
                      const mugl::ClassLookup& classes,
                      const std::string& class_text,
                      const std::string& dataset_path,
                      mugl::DistillOptions options) {
  if (!class_text.empty()) {
    for (absl::string_view part : absl::StrSplit(class_text, ',')) {
      absl::StatusOr<int> id = classes.Resolve(part, "--class");
      if (!id.ok()) return Fail("", id.status());
      options.classes.push_back(*id);
    }
  }
  absl::StatusOr<mugl::DistilledData> data =
      mugl::DistillDataset(generator, options);
  if (!data.ok()) return Fail("making the dataset", data.status());
  std::vector<std::pair<std::string, const mugl::MotionDataset*>> files;
  if (options.held_out_fraction > 0) {
    files.push_back({PartPath(dataset_path, "train"), &data->train});
    files.push_back({PartPath(dataset_path, "heldout"), &data->held_out});
  } else {
    files.push_back({dataset_path, &data->train});
  }
  for (const auto& [path, part] : files) {
    absl::Status written = mugl::WriteMotionDataset(path, *part);
    if (!written.ok()) return Fail(path, written);
    std::cout << path << " (" << part->size << " samples)\n";
  }
  return 0;
}

// --segment: one timeline of those segments, written as mugl-client
// timeline writes it (the same file names and bytes for the same request).
int WriteTimelineFiles(const mugl::Generator& generator,
                       const mugl::ClassLookup& classes,
                       const std::vector<std::string>& segment_texts,
                       const std::vector<mugl::SegmentText>& parsed_segments,
                       mugl::TimelineSpec spec, mugl::ExportFormat format,
                       const std::string& out_dir,
                       mugl::ExportContext context) {
  for (size_t i = 0; i < parsed_segments.size(); ++i) {
    const std::string& text = segment_texts[i];
    const mugl::SegmentText* parsed = &parsed_segments[i];
    absl::StatusOr<int> id = classes.Resolve(
        parsed->class_text, absl::StrCat("--segment \"", text, "\""));
    if (!id.ok()) return Fail("", id.status());
    mugl::TimelineSegment segment;
    segment.class_id = *id;
    segment.seconds = parsed->seconds;
    segment.frames = parsed->frames;
    spec.segments.push_back(segment);
  }
  // The server's default limits (--max_timeline_segments,
  // --max_timeline_seconds).
  absl::StatusOr<mugl::Timeline> timeline =
      mugl::GenerateTimeline(generator, spec, mugl::TimelineLimits{});
  if (!timeline.ok()) return Fail("the timeline", timeline.status());
  context.file_stem = mugl::TimelineFileStem(timeline->motion.seed);
  const std::vector<mugl::Motion> motions = {timeline->motion};
  auto written = mugl::ExportMotions(motions, format, out_dir, context);
  if (!written.ok()) return Fail("writing", written.status());
  absl::StatusOr<std::string> segments = mugl::WriteTimelineSegmentsFile(
      out_dir, timeline->motion, timeline->segments, context);
  if (!segments.ok()) return Fail("writing", segments.status());
  written->push_back(*segments);
  for (const std::string& path : *written) std::cout << path << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Generates MUGL motions from a checkpoint, without a server, and writes "
      "them as JSON, NPY, BVH, HTML, glTF or SMPL-X files."};
  std::string checkpoint_path, class_text, latents_path, format_name = "json",
                                                         out_dir = ".";
  std::string frame_name = "camera", path_name = "fast";
  int count = 1, viewpoint = 0, threads = 0;
  uint64_t seed = 1;
  int64_t first_index = 0;
  bool upsample = false, no_rotations = false;
  app.add_option("--checkpoint,-c", checkpoint_path,
                 "Native checkpoint (.mugl, from mugl-import or mugl-train)")
      ->required();
  CLI::Option* class_option =
      app.add_option("--class", class_text,
                     "Action class: id (0-119) or name, case-insensitive; with "
                     "--latents, one class for all rows or a comma list");
  std::vector<std::string> segment_texts;
  CLI::Option* segment_option =
      app.add_option(
             "--segment", segment_texts,
             "Compose one timeline instead (docs/timelines.md): a "
             "segment, in playing order (repeat it), <class>[:<duration>] "
             "with the duration 4s, 4.5s or 2.5 (seconds) or 30f (frames "
             "of the output), none for the model's own length; written "
             "as timeline_seed<seed>.<ext> and "
             "timeline_seed<seed>.segments.json")
          ->allow_extra_args(false)
          ->excludes(class_option);
  app.add_option("--count,-n", count, "Motions to generate")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--seed", seed, "Seed: motion i is a function of (seed, i)")
      ->capture_default_str();
  app.add_option("--first-index", first_index,
                 "Index of the first motion (to continue a request)")
      ->capture_default_str();
  app.add_option("--viewpoint", viewpoint, "Camera 0, 1 or 2")
      ->capture_default_str();
  app.add_option("--frame", frame_name,
                 "camera (x right, y down, z away; metres) or y-up (y up, "
                 "origin at person 1's first root position)")
      ->capture_default_str()
      ->check(CLI::IsMember({"camera", "y-up"}));
  app.add_flag("--upsample", upsample,
               "4x temporal upsampling (rotations slerped, bones exact)");
  app.add_flag(
      "--no-rotations", no_rotations,
      "Leave the joint rotations out (not with --format bvh, gltf, glb or "
      "smplx)");
  CLI::Option* latents_option = app.add_option(
      "--latents", latents_path,
      "Decode these latents instead of sampling: float32 .npy of "
      "shape (n, 352)");
  app.add_option("--format,-f", format_name,
                 "json, npy, bvh, html, gltf, glb or smplx (SMPL-X "
                 "parameters, one .npz per person)")
      ->capture_default_str();
  std::string smplx_up = "z", body_model_path;
  int num_betas = mugl::kDefaultFittedBetas;
  app.add_option("--smplx-up", smplx_up,
                 "With --format smplx: z (AMASS's z-up world) or y (SMPL-X's "
                 "own y-up)")
      ->capture_default_str()
      ->check(CLI::IsMember({"z", "y"}));
  app.add_option("--body-model", body_model_path,
                 "Your SMPL-X model file (e.g. SMPLX_NEUTRAL.npz): with "
                 "--format smplx its fitted betas, with gltf/glb its skinned "
                 "mesh");
  app.add_option("--num-betas", num_betas,
                 "With --body-model: shape coefficients fitted")
      ->capture_default_str()
      ->check(CLI::Range(1, 300));
  app.add_option("--out,-o", out_dir, "Output folder")->capture_default_str();
  app.add_option("--threads", threads, "Threads (0 = one per core)")
      ->capture_default_str();
  app.add_option("--decode-path", path_name,
                 "fast (folded, BLAS) or plain (LibTorch modules)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "plain"}));
  std::string dataset_path, curve_name = "l-minus-1";
  mugl::DistillOptions distill;
  CLI::Option* dataset_option = app.add_option(
      "--dataset", dataset_path,
      "Write a training data file (HDF5, the published layout) "
      "instead of motions; with --held-out-fraction F > 0, writes "
      "OUT.train.h5 and OUT.heldout.h5 (OUT = the path without "
      ".h5). --class limits it to a comma list of classes");
  app.add_option("--per-class", distill.per_class,
                 "With --dataset: samples per class (train + held-out)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--held-out-fraction", distill.held_out_fraction,
                 "With --dataset: fraction of each class held out, chosen by "
                 "a shuffle keyed by (seed, class)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--seq-curve", curve_name,
                 "With --dataset: target length curve, l-minus-1 (n/(L-1)) "
                 "or l (n/L)")
      ->capture_default_str()
      ->check(CLI::IsMember({"l-minus-1", "l"}));
  segment_option->excludes(latents_option)->excludes(dataset_option);
  CLI11_PARSE(app, argc, argv);

  // --segment's syntax, before the checkpoint is loaded (classes are
  // resolved against its manifest later).
  std::vector<mugl::SegmentText> segments;
  for (const std::string& text : segment_texts) {
    absl::StatusOr<mugl::SegmentText> parsed = mugl::ParseSegmentText(text);
    if (!parsed.ok()) return Fail("", parsed.status());
    segments.push_back(*std::move(parsed));
  }

  absl::StatusOr<mugl::ExportFormat> format =
      mugl::ParseExportFormat(format_name);
  if (!format.ok()) return Fail("--format", format.status());
  std::optional<mugl::SmplxBodyModel> body_model;
  if (!body_model_path.empty()) {
    if (*format != mugl::ExportFormat::kSmplx &&
        *format != mugl::ExportFormat::kGltf &&
        *format != mugl::ExportFormat::kGlb) {
      return Fail("--body-model",
                  absl::InvalidArgumentError(
                      "only --format smplx, gltf and glb use a body model"));
    }
    absl::StatusOr<mugl::SmplxBodyModel> model =
        mugl::ReadSmplxBodyModel(body_model_path);
    if (!model.ok()) return Fail("--body-model", model.status());
    body_model = *std::move(model);
  }

  absl::StatusOr<mugl::Checkpoint> checkpoint =
      mugl::ReadCheckpoint(checkpoint_path);
  if (!checkpoint.ok()) return Fail(checkpoint_path, checkpoint.status());
  mugl::GeneratorOptions generator_options;
  generator_options.path =
      path_name == "plain" ? mugl::DecodePath::kPlain : mugl::DecodePath::kFast;
  generator_options.num_threads = threads;
  auto generator = mugl::Generator::Create(*checkpoint, generator_options);
  if (!generator.ok()) return Fail(checkpoint_path, generator.status());
  const mugl::Manifest& manifest = (*generator)->manifest();
  mugl::ClassLookup classes(manifest.class_names);
  if (!dataset_path.empty()) {
    distill.seed = seed;
    distill.viewpoint = viewpoint;
    distill.curve = curve_name == "l" ? mugl::SeqCurve::kOverLength
                                      : mugl::SeqCurve::kOverLengthMinusOne;
    return WriteDatasetFiles(**generator, classes, class_text, dataset_path,
                             distill);
  }

  mugl::OutputOptions options;
  options.frame = frame_name == "y-up" ? mugl::CoordinateFrame::kYUpCentered
                                       : mugl::CoordinateFrame::kCamera;
  options.upsample = upsample;
  options.include_rotations = !no_rotations;

  absl::StatusOr<mugl::ExportContext> context =
      mugl::ExportContextFromManifest(manifest);
  if (!context.ok()) return Fail("checkpoint manifest", context.status());
  context->smplx_up =
      smplx_up == "y" ? mugl::SmplxUpAxis::kY : mugl::SmplxUpAxis::kZ;
  if (body_model.has_value()) {
    absl::StatusOr<std::shared_ptr<const mugl::BodyShape>> body =
        mugl::FitBodyForExport(*body_model, context->skeleton, num_betas);
    if (!body.ok()) return Fail("--body-model", body.status());
    context->body = *std::move(body);
    std::cerr << "mugl-sample: " << mugl::DescribeBodyFit(*context->body)
              << "\n";
  }
  if (!segment_texts.empty()) {
    mugl::TimelineSpec spec;
    spec.seed = seed;
    spec.viewpoint = viewpoint;
    spec.options = options;
    return WriteTimelineFiles(**generator, classes, segment_texts, segments,
                              spec, *format, out_dir, *context);
  }

  absl::StatusOr<std::vector<mugl::Motion>> motions;
  if (!latents_path.empty()) {
    absl::StatusOr<mugl::NpyArray> array = mugl::ReadNpy(latents_path);
    if (!array.ok()) return Fail(latents_path, array.status());
    if (array->shape.size() != 2 || array->shape[1] != 352) {
      return Fail(latents_path,
                  absl::InvalidArgumentError("want latents of shape (n, 352)"));
    }
    absl::StatusOr<std::vector<float>> latents = mugl::NpyAsFloats(*array);
    if (!latents.ok()) return Fail(latents_path, latents.status());
    const int rows = static_cast<int>(array->shape[0]);
    std::vector<int> class_ids;
    for (absl::string_view part : absl::StrSplit(class_text, ',')) {
      absl::StatusOr<int> id = classes.Resolve(part, "--class");
      if (!id.ok()) return Fail("", id.status());
      class_ids.push_back(*id);
    }
    if (class_ids.size() == 1) class_ids.assign(rows, class_ids[0]);
    if (static_cast<int>(class_ids.size()) != rows) {
      return Fail("--class", absl::InvalidArgumentError(
                                 "give one class, or one per latent row"));
    }
    motions =
        (*generator)->DecodeLatents(*latents, class_ids, viewpoint, options);
  } else {
    if (class_text.empty()) {
      return Fail("--class", absl::InvalidArgumentError("required"));
    }
    absl::StatusOr<int> id = classes.Resolve(class_text, "--class");
    if (!id.ok()) return Fail("", id.status());
    motions = (*generator)
                  ->GenerateRequest(*id, seed, count, viewpoint, options,
                                    first_index);
  }
  if (!motions.ok()) return Fail("generating", motions.status());

  auto written = mugl::ExportMotions(*motions, *format, out_dir, *context);
  if (!written.ok()) return Fail("writing", written.status());
  for (const std::string& path : *written) std::cout << path << "\n";
  return 0;
}
