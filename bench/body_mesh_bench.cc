// What the exporters spend per motion: the glTF/GLB export of a native and
// an upsampled two-person motion, with the tapered boxes and with an SMPL-X
// body of realistic size (10,475 vertices, 20,908 faces: a synthetic model,
// tests/motion/body/synthetic_body_model.h, since the official files may not
// be shipped), and the JSON export for comparison. Motions come from a
// random checkpoint. docs/benchmarks.md gives the command and figures:
//   build/bench/body_mesh_bench --benchmark_repetitions=5 \
//       --benchmark_report_aggregates_only=true --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/export/export_context.h"
#include "motion/export/gltf_writer.h"
#include "motion/export/json_writer.h"
#include "tests/motion/body/synthetic_body_model.h"

namespace mugl {
namespace {

void Die(const absl::Status& status) {
  std::cerr << status << "\n";
  std::exit(1);
}

struct Setup {
  std::unique_ptr<Generator> generator;
  ExportContext plain;
  ExportContext with_body;
  Motion native;
  Motion upsampled;
};

const Setup& TheSetup() {
  static const Setup* const setup = [] {
    auto* s = new Setup;
    absl::StatusOr<Checkpoint> checkpoint =
        MakeRandomCheckpoint(SyntheticManifest("export-bench"), 5);
    if (!checkpoint.ok()) Die(checkpoint.status());
    absl::StatusOr<std::unique_ptr<Generator>> generator =
        Generator::Create(*checkpoint);
    if (!generator.ok()) Die(generator.status());
    s->generator = *std::move(generator);
    absl::StatusOr<ExportContext> context =
        ExportContextFromManifest(s->generator->manifest());
    if (!context.ok()) Die(context.status());
    s->plain = *context;
    // A two-person class.
    const Manifest& manifest = s->generator->manifest();
    int two = 0;
    for (size_t c = 0; c < manifest.class_num_people.size(); ++c) {
      if (manifest.class_num_people[c] == 2) two = static_cast<int>(c);
    }
    OutputOptions options;
    absl::StatusOr<std::vector<Motion>> motions =
        s->generator->GenerateRequest(two, 7, 1, 0, options, 0);
    if (!motions.ok()) Die(motions.status());
    s->native = (*motions)[0];
    options.upsample = true;
    motions = s->generator->GenerateRequest(two, 7, 1, 0, options, 0);
    if (!motions.ok()) Die(motions.status());
    s->upsampled = (*motions)[0];

    testing::SyntheticModelOptions body;
    body.num_vertices = 10475;
    body.num_faces = 20908;
    body.num_shape_dirs = 20;
    absl::StatusOr<SmplxBodyModel> model = ParseSmplxBodyModel(
        testing::SyntheticSmplxModelNpz(1, body), "SMPLX_SYNTHETIC.npz");
    if (!model.ok()) Die(model.status());
    absl::StatusOr<BodyShape> shape =
        FitBodyShape(*model, s->plain.skeleton, 10);
    if (!shape.ok()) Die(shape.status());
    s->with_body = s->plain;
    s->with_body.body = std::make_shared<const BodyShape>(*std::move(shape));
    return s;
  }();
  return *setup;
}

enum class Kind { kGltf, kGlb, kJson };

void BM_Export(benchmark::State& state, Kind kind, bool upsampled, bool body) {
  const Setup& s = TheSetup();
  const Motion& motion = upsampled ? s.upsampled : s.native;
  const ExportContext& context = body ? s.with_body : s.plain;
  size_t bytes = 0;
  for (auto _ : state) {
    absl::StatusOr<std::string> out =
        kind == Kind::kGltf  ? MotionToGltf(motion, context)
        : kind == Kind::kGlb ? MotionToGlb(motion, context)
                             : MotionJsonText(motion, context);
    if (!out.ok()) Die(out.status());
    bytes = out->size();
    benchmark::DoNotOptimize(out->data());
  }
  state.counters["frames"] = motion.num_frames;
  state.counters["file_bytes"] = static_cast<double>(bytes);
}

BENCHMARK_CAPTURE(BM_Export, GlbNativeBoxes, Kind::kGlb, false, false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, GlbNativeBody, Kind::kGlb, false, true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, GlbUpsampledBoxes, Kind::kGlb, true, false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, GlbUpsampledBody, Kind::kGlb, true, true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, GltfNativeBoxes, Kind::kGltf, false, false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, GltfNativeBody, Kind::kGltf, false, true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Export, JsonNative, Kind::kJson, false, false)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mugl

BENCHMARK_MAIN();
