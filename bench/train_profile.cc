// Where one training step spends its time, stage by stage: the forward
// stages timed one by one (a stage's tensors are ready when its call
// returns: LibTorch on the CPU is synchronous), the backward pass by
// autograd node (LibTorch's legacy profiler; nodes run one after another,
// so their times add up), and the optimiser step. The same synthetic batch
// as train_bench (batch 100, 2 threads unless told otherwise).
//
//   build/bench/train_profile [--steps 10] [--batch 100] [--threads 2]
//       [--blas-threads N (default: --threads)]
//
// Prints milliseconds per step, the median over the steps after one warm-up
// step. For docs/training.md's per-stage profile.
#include <time.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "bench/train_step_setup.h"
#include "train/allocator_tuning.h"
#include "train/loss.h"
#include "train/train_forward.h"

namespace mugl {
namespace {

using Clock = std::chrono::steady_clock;

// CPU time of the whole process (every thread), milliseconds.
double ProcessCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int Run(int steps, int batch, int threads, int blas_threads) {
  TrainStepSetup s(batch, threads);
  if (blas_threads > 0) openblas_set_num_threads(blas_threads);
  std::map<std::string, std::vector<double>> stages;  // ms per step
  std::vector<std::string> order;
  auto record = [&](const std::string& name, double ms) {
    if (!stages.count(name)) order.push_back(name);
    stages[name].push_back(ms);
  };
  std::map<std::string, std::vector<double>> backward_nodes;
  for (int step = 0; step <= steps; ++step) {
    const bool keep = step > 0;
    StageTimes times;
    const double cpu_start = ProcessCpuMs();
    Clock::time_point start = Clock::now();
    torch::Tensor total = s.ForwardLoss(&times);
    Clock::time_point forward_done = Clock::now();
    s.adam->ZeroGrad();
    torch::autograd::profiler::thread_event_lists events;
    {
      torch::autograd::profiler::ProfilerConfig config(
          torch::autograd::profiler::ProfilerState::CPU);
      torch::autograd::profiler::enableProfilerLegacy(config);
      total.backward();
      events = torch::autograd::profiler::disableProfilerLegacy();
    }
    Clock::time_point backward_done = Clock::now();
    s.adam->Step(1e-4);
    Clock::time_point adam_done = Clock::now();
    const double cpu_ms = ProcessCpuMs() - cpu_start;
    if (!keep) continue;
    record("step (process CPU time, all threads)", cpu_ms);
    for (const auto& [name, ms] : times.stages) record("forward: " + name, ms);
    auto ms = [](Clock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count();
    };
    record("forward (all)", ms(forward_done - start));
    record("backward (all)", ms(backward_done - forward_done));
    record("adam", ms(adam_done - backward_done));
    record("step (all)", ms(adam_done - start));
    // Backward nodes: top-level events whose names end in "Backward<n>" (or
    // a custom function's node), push/pop pairs on the engine's threads.
    std::map<std::string, double> per_node;
    for (const auto& list : events) {
      std::vector<const torch::autograd::profiler::LegacyEvent*> stack;
      for (const auto& e : list) {
        if (e.kind() == torch::autograd::profiler::EventKind::PushRange) {
          stack.push_back(&e);
        } else if (e.kind() == torch::autograd::profiler::EventKind::PopRange &&
                   !stack.empty()) {
          const auto* begin = stack.back();
          stack.pop_back();
          std::string name = begin->name();
          const bool node = name.find("Backward") != std::string::npos ||
                            name.find("CppNode") != std::string::npos;
          bool nested = false;
          for (const auto* outer : stack) {
            std::string o = outer->name();
            if (o.find("Backward") != std::string::npos ||
                o.find("CppNode") != std::string::npos) {
              nested = true;
            }
          }
          if (node && !nested) {
            per_node[name] += begin->cpuElapsedUs(e) / 1000.0;
          }
        }
      }
    }
    for (const auto& [name, t] : per_node) backward_nodes[name].push_back(t);
  }
  std::printf("training step, batch %d, %d threads, median of %d steps (ms)\n",
              batch, threads, steps);
  for (const auto& name : order) {
    std::printf("  %-44s %9.2f\n", name.c_str(), Median(stages[name]));
  }
  std::vector<std::pair<double, std::string>> nodes;
  for (auto& [name, v] : backward_nodes) {
    v.resize(steps, 0.0);
    nodes.emplace_back(Median(v), name);
  }
  std::sort(nodes.rbegin(), nodes.rend());
  std::printf("backward by autograd node (ms, the 25 largest):\n");
  for (size_t i = 0; i < nodes.size() && i < 25; ++i) {
    std::printf("  %-60s %9.2f\n", nodes[i].second.c_str(), nodes[i].first);
  }
  const double step_ms = Median(stages["step (all)"]);
  std::printf("samples/s: %.1f\n", step_ms > 0 ? batch * 1000.0 / step_ms : 0);
  return 0;
}

}  // namespace
}  // namespace mugl

// Like mugl-train: passive OpenMP waits unless the caller chose a policy
// (libgomp reads it only at start-up, hence the re-exec).
int main(int argc, char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    // OpenBLAS's workers likewise spin for 2^28 cycles after each product
    // unless told to sleep sooner (4 = 2^4, its minimum): measured, a
    // 2-thread step's CPU time 270 -> 150 ms, its wall time 135 -> 110 ms.
    setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);
    execv("/proc/self/exe", argv);
  }
  mugl::TuneAllocatorForTraining();  // as mugl-train
  int steps = 10, batch = 100, threads = 2, blas_threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--steps"))
      steps = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--batch"))
      batch = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads"))
      threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--blas-threads"))
      blas_threads = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr,
                   "usage: %s [--steps N] [--batch B] [--threads T] "
                   "[--blas-threads N]\n",
                   argv[0]);
      return 2;
    }
  }
  if (steps < 1 || batch < 1 || threads < 1) {
    std::fprintf(stderr, "train_profile: --steps, --batch, --threads >= 1\n");
    return 2;
  }
  return mugl::Run(steps, batch, threads, blas_threads);
}
