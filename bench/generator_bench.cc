// Motions per second of the generator, latents to joint positions (forward
// kinematics and trajectory included), for the plain and the fast decode
// path, at several batch sizes and thread counts; and, for scale, what one
// core's OpenBLAS single-precision matrix product reaches (BM_SgemmPeak,
// GFLOP/s). Run:
//   build/bench/generator_bench --benchmark_counters_tabular=true
// It uses the published weights when ../shared/mugl-official is present
// (MUGL_OFFICIAL_DIR overrides), else a random network of the same shape.
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <cblas.h>

#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "bench/bench_checkpoint.h"
#include "model/checkpoint.h"
#include "model/generator.h"

extern "C" void openblas_set_num_threads(int num_threads);

namespace mugl {
namespace {

const Checkpoint& BenchCheckpoint() {
  return bench::BenchCheckpoint().checkpoint;
}

const Generator& BenchGenerator(DecodePath path, int threads) {
  static std::map<std::pair<DecodePath, int>, std::unique_ptr<Generator>>
      generators;
  std::unique_ptr<Generator>& slot = generators[{path, threads}];
  if (!slot) slot = *Generator::Create(BenchCheckpoint(), {path, threads});
  return *slot;
}

void BM_Generate(benchmark::State& state, DecodePath path) {
  const int batch = state.range(0);
  const int threads = state.range(1);
  const Generator& generator = BenchGenerator(path, threads);
  at::set_num_threads(threads);  // the plain path's LibTorch threads
  std::vector<MotionSpec> specs(batch);
  int64_t next_index = 0;
  for (auto _ : state) {
    for (int i = 0; i < batch; ++i) {
      specs[i] = MotionSpec{static_cast<int>(next_index % 120), 0, 42,
                            next_index, OutputOptions{}};
      ++next_index;
    }
    auto motions = generator.Generate(specs);
    if (!motions.ok()) {
      state.SkipWithError(std::string(motions.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(motions->data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["motions_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * batch,
                         benchmark::Counter::kIsRate);
}

void Sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"batch", "threads"});
  for (int threads : {1, 2}) {
    for (int batch : {1, 16, 64, 256}) b->Args({batch, threads});
  }
  b->UseRealTime()->MinTime(0.5);
}

// One thread's sgemm on square n x n matrices: the arithmetic ceiling the
// decoder's matrix products run against.
void BM_SgemmPeak(benchmark::State& state) {
  const int n = state.range(0);
  openblas_set_num_threads(1);
  std::vector<float> a(static_cast<size_t>(n) * n, 0.5f), b(a.size(), 0.25f),
      c(a.size());
  for (auto _ : state) {
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1.0f,
                a.data(), n, b.data(), n, 0.0f, c.data(), n);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP_per_s"] = benchmark::Counter(
      2.0 * n * n * n * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SgemmPeak)->Arg(256)->Arg(1024)->UseRealTime()->MinTime(0.5);

BENCHMARK_CAPTURE(BM_Generate, fast, DecodePath::kFast)->Apply(Sizes);
BENCHMARK_CAPTURE(BM_Generate, plain, DecodePath::kPlain)->Apply(Sizes);

}  // namespace
}  // namespace mugl

BENCHMARK_MAIN();
