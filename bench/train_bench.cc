// Training throughput: samples/s of one optimisation step (forward,
// backward, Adam) on a batch of 100 synthetic samples, 2 threads, for
// MuglNet's module-by-module forward (which mirrors the published Python
// trainer layer by layer) and for the training-speed forward
// (train/train_forward.h); plus the parts that dominate a step.
//
//   build/bench/train_bench --benchmark_counters_tabular=true
//
// The modules path calls the same LibTorch kernels layer by layer as the
// published model/model.py calls them. The published Python trainer itself
// is timed by bench/train_peer_step.py; bench/train_vs_peer alternates it
// with BM_TrainStepFast.
#include <benchmark/benchmark.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cstdlib>

#include "bench/train_step_setup.h"
#include "train/allocator_tuning.h"

namespace mugl {
namespace {

constexpr int kBatch = 100;
constexpr int kThreads = 2;

using Setup = TrainStepSetup;

Setup& Shared() {
  static Setup* setup = new Setup(kBatch, kThreads);
  return *setup;
}

void SetRate(benchmark::State& state) {
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kBatch,
                         benchmark::Counter::kIsRate);
}

void BM_TrainStepModules(benchmark::State& state) {
  Setup& s = Shared();
  for (auto _ : state) s.Step(false);
  SetRate(state);
}
BENCHMARK(BM_TrainStepModules)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TrainStepFast(benchmark::State& state) {
  Setup& s = Shared();
  for (auto _ : state) s.Step(true);
  SetRate(state);
}
BENCHMARK(BM_TrainStepFast)->Unit(benchmark::kMillisecond)->UseRealTime();

// The parts.
void BM_Conv1BlockModules(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor x =
      torch::randn({kBatch * 64, 1, 44, 2}, torch::requires_grad());
  for (auto _ : state) s.net->conv1->forward(x).sum().backward();
  SetRate(state);
}
BENCHMARK(BM_Conv1BlockModules)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Conv1BlockFast(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor x =
      torch::randn({kBatch * 64, 1, 44, 2}, torch::requires_grad());
  for (auto _ : state) OneChannelBlock1x1(*s.net->conv1, x).sum().backward();
  SetRate(state);
}
BENCHMARK(BM_Conv1BlockFast)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Encoder1Modules(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor x = torch::randn({kBatch * 64, 1, 48, 6});
  for (auto _ : state) s.net->encoder1->forward(x).sum().backward();
  SetRate(state);
}
BENCHMARK(BM_Encoder1Modules)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Encoder1Fast(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor x = torch::randn({kBatch * 64, 1, 48, 6});
  for (auto _ : state) OneChannelBlock5x5(*s.net->encoder1, x).sum().backward();
  SetRate(state);
}
BENCHMARK(BM_Encoder1Fast)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ForwardKinematics(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor r = s.t.rot6d.clone().requires_grad_();
  const bool reference = state.range(0) == 1;
  for (auto _ : state) {
    PositionsFromRot6d(r, s.t.mean_pose, reference).sum().backward();
  }
  state.SetLabel(reference ? "per-joint matmuls" : "fused");
  SetRate(state);
}
BENCHMARK(BM_ForwardKinematics)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MixtureKl(benchmark::State& state) {
  Setup& s = Shared();
  torch::Tensor z = torch::randn({kBatch, 352}, torch::requires_grad());
  torch::Tensor var = torch::rand({kBatch, 352}) + 0.5;
  for (auto _ : state) {
    MixtureKl(z, z * 0.5, var, s.net->PriorMeans(), s.net->PriorVariances())
        .backward();
  }
  SetRate(state);
}
BENCHMARK(BM_MixtureKl)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mugl

// Like mugl-train: passive OpenMP waits unless the caller chose a policy
// (libgomp reads it only at start-up, hence the re-exec).
int main(int argc, char** argv) {
  mugl::TuneAllocatorForTraining();  // as mugl-train
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    // OpenBLAS's workers likewise spin for 2^28 cycles after each product
    // unless told to sleep sooner (4 = 2^4, its minimum): measured, a
    // 2-thread step's CPU time 270 -> 150 ms, its wall time 135 -> 110 ms.
    setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);
    execv("/proc/self/exe", argv);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
