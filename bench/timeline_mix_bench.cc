// Timelines sharing the batcher with ordinary Generate calls (issue 24, item
// 5): an in-process mugl-server on loopback with the published checkpoint,
// G client threads calling Generate (64 motions of a class, again and again)
// and, in the mixed phases, K client threads calling GenerateTimeline (the
// 60-second, 10-segment, two-person, 30 fps timeline of docs/timelines.md,
// 736 candidate motions each). Phases alternate (Generate alone, mixed) for
// `--rounds`; it prints per phase the Generate motions/s and call latency
// (p50, p99), the timelines/s and the share of the batcher's motions the
// timelines took, and, over the rounds, the medians and the fairness ratio:
// Generate's throughput in the mixed phases over what its fair share of the
// baseline would be, (1 - timeline share) * baseline (>= 1: timelines cost
// Generate no more than the motions they make).
//
//   build/bench/timeline_mix_bench --checkpoint weights/mugl-official-199.mugl
//
// A bounded run (rounds x 2 phases x --seconds), loopback only.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "mugl/v1/motion.grpc.pb.h"
#include "server/server.h"

namespace {

using mugl::v1::MotionGenerator;

struct PhaseResult {
  double generate_motions_per_s = 0;
  double p50_ms = 0, p99_ms = 0;
  double timelines_per_s = 0;
  double timeline_share = 0;  // timeline candidate motions / all motions
};

constexpr int kTimelineCandidates = 736;  // TimelineMotionCost of the spec

mugl::v1::GenerateTimelineRequest SixtySeconds(uint64_t seed) {
  mugl::v1::GenerateTimelineRequest request;
  for (int c : {58, 55, 9, 52, 25, 119, 36, 59, 111, 35}) {
    mugl::v1::TimelineSegment* segment = request.add_segments();
    segment->set_class_id(c);
    segment->set_seconds(6);
  }
  request.set_seed(seed);
  request.set_upsample(true);
  return request;
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         static_cast<size_t>(p * values.size()))];
}

PhaseResult RunPhase(int port, int generate_clients, int timeline_clients,
                     absl::Duration length, uint64_t seed_base) {
  std::atomic<bool> stop{false};
  std::atomic<int64_t> generate_motions{0}, timelines{0};
  absl::Mutex mu;
  std::vector<double> latencies;
  std::vector<std::thread> threads;
  const auto channel = [port] {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    return grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port),
                                     grpc::InsecureChannelCredentials(), args);
  };
  for (int c = 0; c < generate_clients; ++c) {
    threads.emplace_back([&, c] {
      auto stub = MotionGenerator::NewStub(channel());
      for (uint64_t i = 0; !stop.load(); ++i) {
        mugl::v1::GenerateRequest request;
        request.set_class_id(static_cast<int>((c * 7 + i) % 120));
        request.set_count(64);
        request.set_seed(seed_base + c * 1000003 + i + 1);
        grpc::ClientContext context;
        const absl::Time start = absl::Now();
        auto reader = stub->Generate(&context, request);
        mugl::v1::Motion motion;
        int64_t got = 0;
        while (reader->Read(&motion)) ++got;
        if (!reader->Finish().ok()) continue;
        generate_motions += got;
        absl::MutexLock lock(&mu);
        latencies.push_back(absl::ToDoubleMilliseconds(absl::Now() - start));
      }
    });
  }
  for (int c = 0; c < timeline_clients; ++c) {
    threads.emplace_back([&, c] {
      auto stub = MotionGenerator::NewStub(channel());
      for (uint64_t i = 0; !stop.load(); ++i) {
        grpc::ClientContext context;
        auto reader = stub->GenerateTimeline(
            &context, SixtySeconds(seed_base + c * 1000003 + i + 1));
        mugl::v1::TimelinePart part;
        while (reader->Read(&part)) {
        }
        if (reader->Finish().ok()) ++timelines;
      }
    });
  }
  const absl::Time start = absl::Now();
  absl::SleepFor(length);
  stop = true;
  for (std::thread& t : threads) t.join();
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);
  PhaseResult result;
  result.generate_motions_per_s = generate_motions.load() / seconds;
  result.timelines_per_s = timelines.load() / seconds;
  const double timeline_motions =
      static_cast<double>(timelines.load()) * kTimelineCandidates;
  const double all = timeline_motions + generate_motions.load();
  result.timeline_share = all > 0 ? timeline_motions / all : 0;
  result.p50_ms = Percentile(latencies, 0.5);
  result.p99_ms = Percentile(latencies, 0.99);
  return result;
}

double Median(std::vector<double> v) { return Percentile(std::move(v), 0.5); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Timelines and Generate calls sharing one server's batcher"};
  std::string checkpoint = "weights/mugl-official-199.mugl";
  int generate_clients = 4, timeline_clients = 1, rounds = 3, threads = 2;
  double seconds = 4;
  app.add_option("--checkpoint", checkpoint, "Native checkpoint to serve")
      ->capture_default_str();
  app.add_option("--generate-clients", generate_clients)->capture_default_str();
  app.add_option("--timeline-clients", timeline_clients)->capture_default_str();
  app.add_option("--rounds", rounds)
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  app.add_option("--seconds", seconds, "Length of each phase")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 60.0));
  app.add_option("--threads", threads, "Generator threads")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  mugl::server::ServerOptions options;
  options.address = "127.0.0.1:0";
  options.admin_address = "127.0.0.1:0";
  options.metrics_address = "127.0.0.1:0";
  options.checkpoint_path = checkpoint;
  options.registry.generator_options.num_threads = threads;
  auto server = mugl::server::MuglServer::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "timeline_mix_bench: %s\n",
                 server.status().ToString().c_str());
    return 1;
  }
  const int port = (*server)->port();
  std::printf(
      "%d Generate clients (64 motions a call), %d timeline clients "
      "(60 s, 10 segments, 30 fps, %d candidates), %d generator "
      "threads, %.1f s phases\n",
      generate_clients, timeline_clients, kTimelineCandidates, threads,
      seconds);
  std::printf("%-6s %-9s %12s %9s %9s %12s %9s\n", "round", "phase",
              "gen mot/s", "p50 ms", "p99 ms", "timelines/s", "tl share");
  std::vector<double> base, mixed, fair, base_p99, mixed_p99, per_s;
  const absl::Duration length = absl::Seconds(seconds);
  for (int r = 0; r < rounds; ++r) {
    const PhaseResult a =
        RunPhase(port, generate_clients, 0, length, 1000000ull * (2 * r + 1));
    const PhaseResult b = RunPhase(port, generate_clients, timeline_clients,
                                   length, 1000000ull * (2 * r + 2));
    for (const auto& [name, p] :
         {std::pair<const char*, const PhaseResult*>{"alone", &a},
          {"mixed", &b}}) {
      std::printf("%-6d %-9s %12.0f %9.1f %9.1f %12.2f %9.3f\n", r + 1, name,
                  p->generate_motions_per_s, p->p50_ms, p->p99_ms,
                  p->timelines_per_s, p->timeline_share);
    }
    base.push_back(a.generate_motions_per_s);
    mixed.push_back(b.generate_motions_per_s);
    fair.push_back(b.generate_motions_per_s /
                   ((1 - b.timeline_share) * a.generate_motions_per_s));
    base_p99.push_back(a.p99_ms);
    mixed_p99.push_back(b.p99_ms);
    per_s.push_back(b.timelines_per_s);
  }
  std::printf(
      "medians: Generate alone %.0f motions/s (p99 %.1f ms), mixed %.0f "
      "motions/s (p99 %.1f ms) with %.2f timelines/s; fairness (mixed / "
      "((1 - share) * alone)) %.2f\n",
      Median(base), Median(base_p99), Median(mixed), Median(mixed_p99),
      Median(per_s), Median(fair));
  (*server)->Shutdown(absl::Seconds(5));
  return 0;
}
