// Timelines per second (issue 24): the 60-second, 10-segment, two-person
// timeline of docs/timelines.md at 30 fps (upsampled), with two generator
// threads: the whole GenerateTimeline, and its two phases (the candidates:
// plan + Generator::Generate; the composition: ComposeTimeline). Run:
//   build/bench/timeline_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true  (one line)
// Published weights when ../shared/mugl-official is present (or
// MUGL_OFFICIAL_DIR), else a random network of the same shape.
#include <benchmark/benchmark.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_checkpoint.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/timeline_generator.h"
#include "motion/timeline/timeline_compose.h"
#include "motion/timeline/timeline_plan.h"

namespace mugl {
namespace {

const Generator& BenchGenerator() {
  static const Generator* generator = [] {
    const Checkpoint& checkpoint = bench::BenchCheckpoint().checkpoint;
    return Generator::Create(checkpoint, {DecodePath::kFast, 2})->release();
  }();
  return *generator;
}

// 'walking towards' (58), 'shaking hands' (55), clapping (9), hugging (52),
// hand waving (25), rock-paper-scissors (119), shake head (36), 'walking
// apart' (59), high-five (111), nod head/bow (35): 6 s each, 30 fps.
TimelineSpec SixtySeconds(uint64_t seed) {
  TimelineSpec spec;
  spec.seed = seed;
  spec.options.upsample = true;
  for (int c : {58, 55, 9, 52, 25, 119, 36, 59, 111, 35}) {
    spec.segments.push_back({c, 6.0, 0});
  }
  return spec;
}

void BM_Timeline(benchmark::State& state) {
  const Generator& generator = BenchGenerator();
  uint64_t seed = 0;
  for (auto _ : state) {
    auto timeline = GenerateTimeline(generator, SixtySeconds(seed++));
    if (!timeline.ok()) {
      state.SkipWithError(std::string(timeline.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(timeline->motion.joints.data());
  }
  const TimelineSpec spec = SixtySeconds(0);
  state.counters["motions"] = static_cast<double>(TimelineMotionCost(
      PlanTimelineCandidates(spec, generator.manifest().class_num_people)));
}
BENCHMARK(BM_Timeline)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TimelineCandidates(benchmark::State& state) {
  const Generator& generator = BenchGenerator();
  uint64_t seed = 0;
  for (auto _ : state) {
    const TimelineSpec spec = SixtySeconds(seed++);
    auto candidates = GenerateTimelineCandidates(
        generator,
        PlanTimelineCandidates(spec, generator.manifest().class_num_people),
        spec.viewpoint);
    if (!candidates.ok()) {
      state.SkipWithError("candidates failed");
      break;
    }
    benchmark::DoNotOptimize(candidates->data());
  }
}
BENCHMARK(BM_TimelineCandidates)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TimelineCompose(benchmark::State& state) {
  const Generator& generator = BenchGenerator();
  const std::vector<int>& people = generator.manifest().class_num_people;
  const TimelineSpec spec = SixtySeconds(0);
  auto candidates = GenerateTimelineCandidates(
      generator, PlanTimelineCandidates(spec, people), spec.viewpoint);
  if (!candidates.ok()) {
    state.SkipWithError("candidates failed");
    return;
  }
  for (auto _ : state) {
    auto timeline =
        ComposeTimeline(spec, generator.skeleton(), people, *candidates);
    if (!timeline.ok()) {
      state.SkipWithError(std::string(timeline.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(timeline->motion.joints.data());
  }
}
BENCHMARK(BM_TimelineCompose)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mugl

BENCHMARK_MAIN();
