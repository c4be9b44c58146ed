// What the HTTP edge spends turning one generated motion into what it sends,
// per framing (server/http/http_motion_framing.h), against what generating
// it costs: v1::Motion conversion, NDJSON (protobuf's JSON mapping with the
// floats printed by std::to_chars, shortest round-trip), length-delimited
// protobuf, and the generator at batch 64 on one thread. The motions are
// those mugl-loadgen asks for by default (every class, native frame rate,
// no rotations), or with --upsample-like options in the _Upsampled rows.
// Run:
//   build/bench/motion_framing_bench --benchmark_counters_tabular=true
// It uses the published weights when ../shared/mugl-official is present
// (MUGL_OFFICIAL_DIR overrides), else a random network of the same shape.
// docs/benchmarks.md, "Why NDJSON stays below 0.7 of gRPC", reads it.
#include <benchmark/benchmark.h>

#include <charconv>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "bench/bench_checkpoint.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/proto_conversion.h"
#include "server/http/http_json.h"
#include "server/http/http_motion_framing.h"
#include "server/models/loaded_model.h"

namespace mugl {
namespace {

const server::LoadedModel& BenchModel() {
  static const server::LoadedModel* model = [] {
    const Checkpoint* checkpoint = &bench::BenchCheckpoint().checkpoint;
    GeneratorOptions options;
    options.num_threads = 1;
    return new server::LoadedModel(*Generator::Create(*checkpoint, options),
                                   "bench", absl::Now(), 1);
  }();
  return *model;
}

OutputOptions Options(bool upsample) {
  OutputOptions options;
  options.upsample = upsample;
  return options;
}

std::vector<MotionSpec> Specs(int n, bool upsample) {
  std::vector<MotionSpec> specs;
  for (int i = 0; i < n; ++i) {
    specs.push_back(MotionSpec{i % 120, 0, 42, i, Options(upsample)});
  }
  return specs;
}

const std::vector<Motion>& Motions(bool upsample) {
  static std::vector<Motion>* native = nullptr;
  static std::vector<Motion>* upsampled = nullptr;
  std::vector<Motion>*& slot = upsample ? upsampled : native;
  if (slot == nullptr) {
    slot = new std::vector<Motion>(
        *BenchModel().generator->Generate(Specs(240, upsample)));
  }
  return *slot;
}

void Report(benchmark::State& state, const std::vector<Motion>& motions,
            double bytes) {
  double floats = 0;
  for (const Motion& m : motions)
    floats += m.joints.size() + m.trajectory.size();
  state.counters["floats_per_motion"] = floats / motions.size();
  if (bytes > 0) state.counters["bytes_per_motion"] = bytes;
  state.counters["us_per_motion"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 1e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Generate(benchmark::State& state, bool upsample) {
  const std::vector<MotionSpec> specs = Specs(64, upsample);
  for (auto _ : state) {
    auto motions = BenchModel().generator->Generate(specs);
    benchmark::DoNotOptimize(motions->data());
  }
  state.counters["us_per_motion"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 64e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_ToProto(benchmark::State& state, bool upsample) {
  const std::vector<Motion>& motions = Motions(upsample);
  v1::Motion message;
  size_t i = 0;
  for (auto _ : state) {
    server::MotionToProto(motions[i], BenchModel(), 0, Options(upsample),
                          &message);
    benchmark::DoNotOptimize(message.joints().data());
    i = (i + 1) % motions.size();
  }
  Report(state, motions, 0);
}

void BM_Frame(benchmark::State& state, bool upsample,
              server::MotionFraming framing) {
  const std::vector<Motion>& motions = Motions(upsample);
  std::vector<v1::Motion> messages(motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    server::MotionToProto(motions[i], BenchModel(), 0, Options(upsample),
                          &messages[i]);
  }
  std::string frame;
  size_t i = 0;
  double bytes = 0;
  for (auto _ : state) {
    frame.clear();
    if (!server::AppendMotionFrame(framing, messages[i], &frame).ok()) {
      state.SkipWithError("framing failed");
      break;
    }
    bytes += frame.size();
    i = (i + 1) % messages.size();
  }
  Report(state, motions, bytes / std::max<int64_t>(1, state.iterations()));
}

// NDJSON's metadata alone: protobuf's JSON printer on the message without
// its float arrays.
void BM_PrintJsonHead(benchmark::State& state) {
  const std::vector<Motion>& motions = Motions(false);
  std::vector<v1::Motion> heads(motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    v1::Motion full;
    server::MotionToProto(motions[i], BenchModel(), 0, Options(false), &full);
    heads[i].CopyFrom(full);
    heads[i].clear_joints();
    heads[i].clear_trajectory();
    heads[i].clear_rotations();
  }
  std::string text;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(server::PrintJson(heads[i], &text).ok());
    i = (i + 1) % heads.size();
  }
}

// The floor of NDJSON's cost: std::to_chars of one float, the shortest text
// that reads back as the same float.
void BM_ToCharsFloat(benchmark::State& state) {
  const std::vector<Motion>& motions = Motions(false);
  std::vector<float> values;
  for (const Motion& m : motions) {
    values.insert(values.end(), m.joints.begin(), m.joints.end());
  }
  char text[64];
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(std::to_chars(text, text + 64, values[i]).ptr);
    i = (i + 1) % values.size();
  }
  state.counters["ns_per_float"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK_CAPTURE(BM_Generate, Native, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ToProto, Native, false);
BENCHMARK_CAPTURE(BM_Frame, NdjsonNative, false,
                  server::MotionFraming::kNdjson);
BENCHMARK_CAPTURE(BM_Frame, ProtobufNative, false,
                  server::MotionFraming::kProtobuf);
BENCHMARK_CAPTURE(BM_Generate, Upsampled, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ToProto, Upsampled, true);
BENCHMARK_CAPTURE(BM_Frame, NdjsonUpsampled, true,
                  server::MotionFraming::kNdjson);
BENCHMARK_CAPTURE(BM_Frame, ProtobufUpsampled, true,
                  server::MotionFraming::kProtobuf);
BENCHMARK(BM_PrintJsonHead);
BENCHMARK(BM_ToCharsFloat);

}  // namespace
}  // namespace mugl

BENCHMARK_MAIN();
