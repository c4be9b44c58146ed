// The server's Prometheus metrics (prometheus-cpp), all named mugl_*: one
// object owning the registry and every metric family, with one method per
// thing the server records. The /metrics endpoint that exposes the registry
// is http/metrics_endpoint.h, on its own listener.
//
// Who may call it: every server component (each takes a ServerMetrics*, which
// may be null in unit tests). Thread-safe: prometheus-cpp metrics are
// internally synchronised, and the lookup maps have their own locks.
#ifndef MUGL_SERVER_OPS_METRICS_H_
#define MUGL_SERVER_OPS_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <cstdint>
#include <memory>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace mugl::server {

inline constexpr char kGrpcProtocol[] = "grpc";
inline constexpr char kHttpProtocol[] = "http";

class ServerMetrics {
 public:
  // `max_batch_size` sets the top bucket of mugl_batch_size.
  explicit ServerMetrics(int max_batch_size);
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

  // A finished call: mugl_requests_total{protocol,service,method,code} and
  // mugl_request_duration_seconds{protocol,method}. `protocol` is "grpc" or
  // "http" (kGrpcProtocol, kHttpProtocol); `code` is the gRPC code's name,
  // e.g. "OK" (for HTTP calls the code their HTTP status stands for).
  void RecordRequest(absl::string_view protocol, absl::string_view service,
                     absl::string_view method, absl::string_view code,
                     absl::Duration duration);
  // From a Generate call's start to its first motion being sent.
  void RecordTimeToFirstMotion(absl::Duration latency);
  // `motions` motions waited `wait` between being queued and their batch
  // starting.
  void RecordQueueWait(absl::Duration wait, int motions);
  // One model call over `batch_size` motions.
  void RecordModelCall(absl::Duration duration, int batch_size);
  void AddMotionsGenerated(int motions);
  void SetQueuedMotions(int motions);
  void SetOutstandingMotions(int motions);
  void SetActiveGenerateCalls(int calls);
  // A checkpoint load attempt of `model`:
  // mugl_model_loads_total{model,result="success"|"failure"} and
  // mugl_model_load_duration_seconds.
  void RecordModelLoad(const std::string& model, bool success,
                       absl::Duration duration);
  // A version changed state: mugl_model_version_state{model,version,state}
  // is 1 for `to` and gone for `from` (either empty: none, e.g. a new or a
  // forgotten version).
  void SetVersionState(const std::string& model, int64_t version,
                       absl::string_view from, absl::string_view to);
  // mugl_model_info{model,version,model_version,checksum} = 1 while that
  // version is available; gone once it is not.
  void SetModelAvailable(const std::string& model, int64_t version,
                         const std::string& checkpoint_id,
                         const std::string& checksum, bool available);
  // A Generate call admitted on a version:
  // mugl_model_calls_total{model,version}.
  void RecordVersionCall(const std::string& model, int64_t version);
  // A version is gone for good (unloaded and released, or a failed one
  // removed): its mugl_model_calls_total series goes too, so that a server
  // that swaps checkpoints for months keeps a bounded set of series.
  void ForgetVersion(const std::string& model, int64_t version);

  // HTTP listeners (http/http_server.h), by listener name ("http",
  // "metrics"): mugl_http_connections{listener} open now; a connection
  // refused over the cap, mugl_http_connections_refused_total{listener}; one
  // the server closed on a bad client,
  // mugl_http_connections_closed_total{listener,reason}.
  void SetHttpConnections(absl::string_view listener, int connections);
  void AddHttpConnectionRefused(absl::string_view listener);
  void AddHttpConnectionClosed(absl::string_view listener,
                               absl::string_view reason);

 private:
  prometheus::Gauge& GaugeOf(prometheus::Family<prometheus::Gauge>& family,
                             absl::string_view listener,
                             absl::string_view reason);
  prometheus::Counter& CounterOf(
      prometheus::Family<prometheus::Counter>& family,
      absl::string_view listener, absl::string_view reason);

  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& request_duration_;
  prometheus::Histogram& time_to_first_motion_;
  prometheus::Histogram& queue_wait_;
  prometheus::Histogram& model_call_duration_;
  prometheus::Histogram& batch_size_;
  prometheus::Counter& motions_generated_;
  prometheus::Gauge& queued_motions_;
  prometheus::Gauge& outstanding_motions_;
  prometheus::Gauge& active_generate_calls_;
  prometheus::Family<prometheus::Counter>& model_loads_;
  prometheus::Histogram& model_load_duration_;
  prometheus::Family<prometheus::Gauge>& model_info_;
  prometheus::Family<prometheus::Gauge>& version_state_;
  prometheus::Family<prometheus::Counter>& version_calls_;
  prometheus::Family<prometheus::Gauge>& http_connections_;
  prometheus::Family<prometheus::Counter>& http_refused_;
  prometheus::Family<prometheus::Counter>& http_closed_;

  // The labelled series RecordRequest has used, by "service/method/code"
  // and method, so that a request costs one map lookup each.
  absl::Mutex requests_mu_;
  absl::flat_hash_map<std::string, prometheus::Counter*> request_counters_
      ABSL_GUARDED_BY(requests_mu_);
  absl::flat_hash_map<std::string, prometheus::Histogram*> request_histograms_
      ABSL_GUARDED_BY(requests_mu_);

  // The per-version call counters, by "model/version", so that a call costs
  // one map lookup.
  absl::Mutex version_calls_mu_;
  absl::flat_hash_map<std::string, prometheus::Counter*> version_call_counters_
      ABSL_GUARDED_BY(version_calls_mu_);

  // The HTTP listeners' series, by family, listener and reason.
  absl::Mutex http_mu_;
  absl::flat_hash_map<std::string, prometheus::Gauge*> http_gauges_
      ABSL_GUARDED_BY(http_mu_);
  absl::flat_hash_map<std::string, prometheus::Counter*> http_counters_
      ABSL_GUARDED_BY(http_mu_);
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_OPS_METRICS_H_
