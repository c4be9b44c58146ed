// What the exporters cost per motion, format against format, for the same
// motions: rendering the files in memory (RenderExportFiles, what the HTTP
// export does) and writing them into a folder (ExportMotions, what
// mugl-client and mugl-sample do: each file written atomically and flushed).
// The motions: 32 of a two-person class and 32 of a one-person class, with
// rotations, native (7.5 fps) or upsampled (30 fps, the _Upsampled rows).
// Run:
//   build/bench/export_bench --benchmark_counters_tabular=true
// It uses the published weights when ../shared/mugl-official is present
// (MUGL_OFFICIAL_DIR overrides), else a random network of the same shape.
// docs/benchmarks.md, "Export formats", reads it.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "bench/bench_checkpoint.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/motion.h"

namespace mugl {
namespace {

struct BenchData {
  ExportContext context;
  std::vector<Motion> native, upsampled;
};

const BenchData& Data() {
  static const BenchData* data = [] {
    const Checkpoint* checkpoint = &bench::BenchCheckpoint().checkpoint;
    GeneratorOptions options;
    options.num_threads = 1;
    std::unique_ptr<Generator> generator =
        *Generator::Create(*checkpoint, options);
    auto* out = new BenchData;
    out->context = *ExportContextFromManifest(generator->manifest());
    for (bool upsample : {false, true}) {
      OutputOptions output;
      output.upsample = upsample;
      std::vector<Motion>& motions = upsample ? out->upsampled : out->native;
      for (int class_id : {52, 3}) {  // hugging (two people), one person
        std::vector<Motion> some =
            *generator->GenerateRequest(class_id, 7, 32, 0, output);
        for (Motion& m : some) motions.push_back(std::move(m));
      }
    }
    return out;
  }();
  return *data;
}

ExportFormat FormatOf(int64_t index) {
  static const ExportFormat kFormats[] = {
      ExportFormat::kJson, ExportFormat::kSmplx, ExportFormat::kNpy,
      ExportFormat::kBvh, ExportFormat::kGlb};
  return kFormats[index];
}

void Label(benchmark::State& state, const std::vector<Motion>& motions,
           size_t bytes, size_t files) {
  state.SetLabel(std::string(ExportFormatName(FormatOf(state.range(0)))));
  state.counters["motions/s"] =
      benchmark::Counter(static_cast<double>(motions.size()),
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bytes/motion"] =
      static_cast<double>(bytes) / static_cast<double>(motions.size());
  state.counters["files"] = static_cast<double>(files);
}

void Render(benchmark::State& state, const std::vector<Motion>& motions) {
  const ExportFormat format = FormatOf(state.range(0));
  size_t bytes = 0, files = 0;
  for (auto _ : state) {
    absl::StatusOr<std::vector<ExportFile>> rendered =
        RenderExportFiles(motions, format, Data().context);
    if (!rendered.ok()) {
      state.SkipWithError(std::string(rendered.status().message()).c_str());
      return;
    }
    bytes = 0;
    files = rendered->size();
    for (const ExportFile& f : *rendered) bytes += f.bytes.size();
    benchmark::DoNotOptimize(rendered->data());
  }
  Label(state, motions, bytes, files);
}

void Write(benchmark::State& state, const std::vector<Motion>& motions) {
  const ExportFormat format = FormatOf(state.range(0));
  const std::string dir =
      (std::filesystem::temp_directory_path() / "mugl_export_bench").string();
  size_t files = 0;
  for (auto _ : state) {
    absl::StatusOr<std::vector<std::string>> written =
        ExportMotions(motions, format, dir, Data().context);
    if (!written.ok()) {
      state.SkipWithError(std::string(written.status().message()).c_str());
      return;
    }
    files = written->size();
  }
  size_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    bytes += entry.file_size();
  }
  std::filesystem::remove_all(dir);
  Label(state, motions, bytes, files);
}

void BM_Render(benchmark::State& state) { Render(state, Data().native); }
void BM_Render_Upsampled(benchmark::State& state) {
  Render(state, Data().upsampled);
}
void BM_Write(benchmark::State& state) { Write(state, Data().native); }
void BM_Write_Upsampled(benchmark::State& state) {
  Write(state, Data().upsampled);
}
BENCHMARK(BM_Render)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Render_Upsampled)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Write)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Write_Upsampled)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mugl

BENCHMARK_MAIN();
