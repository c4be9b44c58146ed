// mugl-server: flags and signals over MuglServer (server/server.h).
//
//   mugl-server --checkpoint=/models/mugl-official-199.mugl
//       --address=0.0.0.0:50051 --admin_address=127.0.0.1:50052
//       --admin_token_file=/run/secrets/mugl-admin --metrics_port=9464
//
// SIGTERM or SIGINT starts a graceful shutdown (health NOT_SERVING, new calls
// refused with UNAVAILABLE, admitted calls finished for up to
// --drain_timeout_s); the process then exits 0.
#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "server/ops/log.h"
#include "server/security/bearer_token.h"
#include "server/server.h"

ABSL_FLAG(std::string, address, "0.0.0.0:50051",
          "host:port of the MotionGenerator service (and health, "
          "reflection); port 0 picks a free port (logged at start)");
ABSL_FLAG(std::string, admin_address, "127.0.0.1:50052",
          "host:port of the ModelAdmin service; keep it on loopback or a "
          "private network; port 0 picks a free port");
ABSL_FLAG(std::string, metrics_host, "0.0.0.0",
          "host the Prometheus /metrics HTTP endpoint listens on: an IPv4 "
          "or IPv6 address (\"::\": every IPv6 address, and IPv4 ones where "
          "the system maps them)");
ABSL_FLAG(int, metrics_port, 9464,
          "port of the Prometheus /metrics HTTP endpoint; 0 picks a free "
          "port; -1 disables it");
ABSL_FLAG(std::string, http_address, "",
          "host:port of the HTTP/JSON API and the playground page "
          "(docs/http.md), e.g. 0.0.0.0:8080; port 0 picks a free port; "
          "empty (the default) disables it. HTTPS when --tls_cert is set");
ABSL_FLAG(int, http_threads, 2,
          "I/O threads of the HTTP/JSON API; every connection is served by "
          "them, none holds a thread (slow or idle clients cost a socket)");
ABSL_FLAG(double, http_request_timeout_s, 10.0,
          "an HTTP request's head and body must arrive within this of its "
          "first byte (of the connection's accept, for its first request), "
          "seconds; else 408 and the connection is closed");
ABSL_FLAG(double, http_idle_timeout_s, 5.0,
          "an idle keep-alive HTTP connection is closed after this, seconds");
ABSL_FLAG(int, http_max_connections, 10000,
          "HTTP connections open at once; beyond, a new connection gets 503 "
          "with the JSON error body and is closed (at most the process's "
          "file-descriptor limit less 512, which the server raises to its "
          "hard limit at start)");
ABSL_FLAG(std::string, checkpoint, "",
          "native checkpoint (.mugl, written by mugl-import) to serve from "
          "the start; empty: start NOT_SERVING until "
          "ModelAdmin.LoadCheckpoint");
ABSL_FLAG(std::string, model_repository, "",
          "a model repository to serve and watch instead of --checkpoint: "
          "DIR/<model>/<version>/<file>.mugl, integer versions, optional "
          "DIR/<model>/labels (\"stable 3\" lines); see docs/operations.md");
ABSL_FLAG(double, model_repository_poll_interval_s, 5.0,
          "how often the model repository is read for new, removed or "
          "relabelled versions");
ABSL_FLAG(int, model_versions, 1,
          "versions of each model kept available: the latest this many that "
          "load, plus every labelled one (also for --checkpoint and "
          "LoadCheckpoint)");
ABSL_FLAG(std::string, default_model, "",
          "the model of requests that name none; empty: \"mugl\" for "
          "--checkpoint, the only model of a repository that has one");
ABSL_FLAG(std::string, checkpoint_dir, "",
          "when set, ModelAdmin.LoadCheckpoint only loads files that resolve "
          "(realpath) inside this directory (others: PERMISSION_DENIED); "
          "relative request paths are taken relative to it");
ABSL_FLAG(std::string, admin_token, "",
          "bearer token ModelAdmin calls must present as metadata "
          "\"authorization: Bearer <token>\"; prefer --admin_token_file "
          "(command lines are visible to other users)");
ABSL_FLAG(std::string, admin_token_file, "",
          "file holding the admin bearer token (surrounding whitespace "
          "ignored)");
ABSL_FLAG(std::string, tls_cert, "",
          "PEM certificate chain; with --tls_key, both ports speak TLS");
ABSL_FLAG(std::string, tls_key, "", "PEM private key for --tls_cert");
ABSL_FLAG(int, max_count, 256,
          "largest GenerateRequest.count accepted (INVALID_ARGUMENT above)");
ABSL_FLAG(int, max_timeline_segments, 16,
          "GenerateTimeline: the most segments a request may have");
ABSL_FLAG(double, max_timeline_seconds, 120,
          "GenerateTimeline: the longest total duration a request may ask "
          "for, seconds (a segment of the model's own length counts as 8.5 s)");
ABSL_FLAG(int, max_batch_size, 64, "most motions in one batched model call");
ABSL_FLAG(int, max_batch_delay_us, 0,
          "longest a queued motion waits for its batch to fill, "
          "microseconds; 0: a batch runs as soon as the model is free, with "
          "whatever queued while the last one ran (measured best for this "
          "model, docs/benchmarks.md)");
ABSL_FLAG(int, max_queued_motions, 4096,
          "most motions accepted and not yet written to their clients "
          "(queued, being generated, or waiting for a slow reader); a "
          "request that does not fit gets RESOURCE_EXHAUSTED at once");
ABSL_FLAG(int, max_motions_ahead_per_call, 32,
          "most motions of one call generated ahead of what its client has "
          "read (flow control for slow readers)");
ABSL_FLAG(int, stall_timeout_s, 30,
          "a call whose client reads no motion for this long while motions "
          "wait for it is dropped (RESOURCE_EXHAUSTED), seconds");
ABSL_FLAG(int, max_receive_message_bytes, 64 * 1024,
          "largest request message accepted, bytes (RESOURCE_EXHAUSTED "
          "above)");
ABSL_FLAG(int, max_connection_age_s, 0,
          "close client connections (GOAWAY) after this many seconds so "
          "clients behind load balancers rebalance; 0 = never");
ABSL_FLAG(int, max_connection_age_grace_s, 30,
          "time calls on an aged connection get to finish, seconds");
ABSL_FLAG(int, drain_timeout_s, 30,
          "on SIGTERM/SIGINT, how long admitted calls get to finish before "
          "they are cancelled, seconds");
ABSL_FLAG(int, drain_linger_ms, 1000,
          "after the drain, how long connections stay open so clients read "
          "the last bytes of finished calls, milliseconds (at most "
          "--drain_timeout_s)");
ABSL_FLAG(int, model_threads, 0,
          "threads one model call uses, the batcher's own included (the "
          "generator's worker pool; for --decode_path=plain, LibTorch's "
          "intra-op pool via OMP_NUM_THREADS); 0 = one per core");
ABSL_FLAG(int, warmup_motions, 4,
          "motions in the warm-up batch each checkpoint must generate before "
          "it is swapped in");
ABSL_FLAG(std::string, decode_path, "fast",
          "decoder implementation: fast (folded BatchNorm, the project's "
          "fixed-order matrix products) or plain "
          "(the LibTorch modules); both give the same motions within 1e-5");

namespace {

using mugl::server::LogEvent;
using mugl::server::LogLevel;

// Written by OnTerminationSignal, read by main.
int signal_pipe[2] = {-1, -1};

void OnTerminationSignal(int signal) {
  const int saved_errno = errno;
  const unsigned char byte = static_cast<unsigned char>(signal);
  // Async-signal-safe; a full pipe means a signal is already pending.
  [[maybe_unused]] ssize_t ignored = ::write(signal_pipe[1], &byte, 1);
  errno = saved_errno;
}

// Raises the soft limit on open files to the hard one (each HTTP connection
// is a descriptor) and returns `max_connections`, lowered (with a warning) to
// what the limit leaves after 512 for everything else.
int FitToDescriptorLimit(int max_connections) {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return max_connections;
  if (limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
    ::getrlimit(RLIMIT_NOFILE, &limit);
  }
  const long long room = static_cast<long long>(limit.rlim_cur) - 512;
  if (room >= max_connections || limit.rlim_cur == RLIM_INFINITY) {
    return max_connections;
  }
  const int fitted = static_cast<int>(std::max(1LL, room));
  LogEvent(LogLevel::kWarning, "http_max_connections_lowered",
           {{"asked", max_connections},
            {"allowed", fitted},
            {"nofile_limit", static_cast<int64_t>(limit.rlim_cur)}});
  return fitted;
}

int Fail(const std::string& message) {
  LogEvent(LogLevel::kError, "startup_failed", {{"error", message}});
  std::fprintf(stderr, "mugl-server: %s\n", message.c_str());
  return 2;
}

}  // namespace

// glibc's allocator, tuned for a long-running server whose large transient
// buffers (motion messages up to ~350 kB, model batches) come and go on many
// threads: a fixed mmap threshold (the default one rises after the first
// large free, after which such buffers fragment the heaps) and few arenas.
// Without this, resident memory crept up by about 15 MB a minute under the
// soak's mixed load (scripts/soak); MALLOC_ARENA_MAX or
// MALLOC_MMAP_THRESHOLD_ in the environment take precedence.
static void TuneAllocator() {
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") == nullptr) {
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  }
  if (std::getenv("MALLOC_ARENA_MAX") == nullptr) mallopt(M_ARENA_MAX, 2);
}

int main(int argc, char** argv) {
  TuneAllocator();
  absl::SetProgramUsageMessage(
      "Serves MUGL human-motion generation over gRPC (mugl.v1.MotionGenerator,"
      " mugl.v1.ModelAdmin, grpc.health.v1.Health, reflection) with dynamic "
      "batching and Prometheus metrics.\nUsage: mugl-server "
      "--checkpoint=model.mugl [flags]");
  absl::FlagsUsageConfig usage_config;
  // --help lists this file's flags (absl's default looks for a file named
  // after the binary).
  usage_config.contains_help_flags = [](absl::string_view file) {
    return absl::EndsWith(file, "server/main.cc");
  };
  usage_config.contains_helpshort_flags = usage_config.contains_help_flags;
  absl::SetFlagsUsageConfig(usage_config);
  absl::ParseCommandLine(argc, argv);

  // Libraries start threads before main (OpenBLAS's pool), so a signal mask
  // set here would not cover them: handlers write the signal to a pipe that
  // main waits on.
  if (::pipe2(signal_pipe, O_CLOEXEC) != 0) return Fail("pipe() failed");
  struct sigaction action {};
  action.sa_handler = OnTerminationSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const int model_threads = absl::GetFlag(FLAGS_model_threads);
  if (model_threads > 0) {
    // For the plain path: LibTorch sizes its intra-op pool from
    // OMP_NUM_THREADS on a thread's first parallel call; none has run yet.
    setenv("OMP_NUM_THREADS", std::to_string(model_threads).c_str(), 1);
  }  // a negative count is refused with the other options (server_options.h)

  mugl::server::ServerOptions options;
  options.address = absl::GetFlag(FLAGS_address);
  options.admin_address = absl::GetFlag(FLAGS_admin_address);
  const int metrics_port = absl::GetFlag(FLAGS_metrics_port);
  options.metrics_address =
      metrics_port < 0
          ? std::string()
          : absl::StrCat(absl::GetFlag(FLAGS_metrics_host), ":", metrics_port);
  options.http_address = absl::GetFlag(FLAGS_http_address);
  options.http.threads = absl::GetFlag(FLAGS_http_threads);
  options.http.request_timeout =
      absl::Seconds(absl::GetFlag(FLAGS_http_request_timeout_s));
  options.http.idle_timeout =
      absl::Seconds(absl::GetFlag(FLAGS_http_idle_timeout_s));
  options.http.max_connections =
      FitToDescriptorLimit(absl::GetFlag(FLAGS_http_max_connections));
  options.checkpoint_path = absl::GetFlag(FLAGS_checkpoint);
  options.checkpoint_dir = absl::GetFlag(FLAGS_checkpoint_dir);
  options.model_repository = absl::GetFlag(FLAGS_model_repository);
  options.model_repository_poll_interval =
      absl::Seconds(absl::GetFlag(FLAGS_model_repository_poll_interval_s));
  options.registry.latest_versions = absl::GetFlag(FLAGS_model_versions);
  options.registry.default_model = absl::GetFlag(FLAGS_default_model);
  options.admin_token = absl::GetFlag(FLAGS_admin_token);
  if (const std::string file = absl::GetFlag(FLAGS_admin_token_file);
      !file.empty()) {
    if (!options.admin_token.empty()) {
      return Fail("give --admin_token or --admin_token_file, not both");
    }
    absl::StatusOr<std::string> token = mugl::server::ReadTokenFile(file);
    if (!token.ok()) return Fail(std::string(token.status().message()));
    options.admin_token = *token;
  }
  options.tls_cert_path = absl::GetFlag(FLAGS_tls_cert);
  options.tls_key_path = absl::GetFlag(FLAGS_tls_key);
  options.limits.max_count = absl::GetFlag(FLAGS_max_count);
  options.limits.max_timeline_segments =
      absl::GetFlag(FLAGS_max_timeline_segments);
  options.limits.max_timeline_seconds =
      absl::GetFlag(FLAGS_max_timeline_seconds);
  options.scheduler.max_batch_size = absl::GetFlag(FLAGS_max_batch_size);
  options.scheduler.max_batch_delay =
      absl::Microseconds(absl::GetFlag(FLAGS_max_batch_delay_us));
  options.scheduler.max_queued_motions =
      absl::GetFlag(FLAGS_max_queued_motions);
  options.scheduler.max_motions_ahead_per_call =
      absl::GetFlag(FLAGS_max_motions_ahead_per_call);
  options.scheduler.stall_timeout =
      absl::Seconds(absl::GetFlag(FLAGS_stall_timeout_s));
  options.max_receive_message_bytes =
      absl::GetFlag(FLAGS_max_receive_message_bytes);
  options.max_connection_age =
      absl::Seconds(absl::GetFlag(FLAGS_max_connection_age_s));
  options.max_connection_age_grace =
      absl::Seconds(absl::GetFlag(FLAGS_max_connection_age_grace_s));
  options.drain_linger =
      absl::Milliseconds(std::max(0, absl::GetFlag(FLAGS_drain_linger_ms)));
  options.registry.warmup_motions = absl::GetFlag(FLAGS_warmup_motions);
  options.registry.generator_options.num_threads = model_threads;
  const std::string decode_path = absl::GetFlag(FLAGS_decode_path);
  if (decode_path == "fast") {
    options.registry.generator_options.path = mugl::DecodePath::kFast;
  } else if (decode_path == "plain") {
    options.registry.generator_options.path = mugl::DecodePath::kPlain;
  } else {
    return Fail("decode_path: must be fast or plain");
  }
  const absl::Duration drain_timeout =
      absl::Seconds(absl::GetFlag(FLAGS_drain_timeout_s));

  absl::StatusOr<std::unique_ptr<mugl::server::MuglServer>> server =
      mugl::server::MuglServer::Start(options);
  if (!server.ok()) return Fail(server.status().ToString());
  // A line for scripts and tests that start the server on port 0.
  std::printf(
      "mugl-server listening port=%d admin_port=%d metrics_port=%d "
      "http_port=%d\n",
      (*server)->port(), (*server)->admin_port(), (*server)->metrics_port(),
      (*server)->http_port());
  std::fflush(stdout);

  // poll() before read(): a handler interrupts poll() even with SA_RESTART,
  // whereas a blocking read() restarts. Under ThreadSanitizer the handler
  // runs only once the thread is out of the system call (TSan defers it), so
  // a read() would wait for a byte that is never written.
  unsigned char received = 0;
  for (;;) {
    pollfd readable{signal_pipe[0], POLLIN, 0};
    const int ready = ::poll(&readable, 1, -1);
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t n = ::read(signal_pipe[0], &received, 1);
    if (n == 1 || n == 0 || errno != EINTR) break;
  }
  LogEvent(LogLevel::kInfo, "signal_received",
           {{"signal", received == SIGTERM ? "SIGTERM" : "SIGINT"}});
  const bool drained = (*server)->Shutdown(drain_timeout);
  server->reset();
  LogEvent(LogLevel::kInfo, "exiting", {{"drained", drained}});
  return 0;
}
