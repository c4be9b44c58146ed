// The Prometheus scrape endpoint: GET /metrics answers the registry in the
// text exposition format (prometheus::TextSerializer); any other path is
// 404. Served by its own HttpServer (http_server.h: the same event-driven
// code as the HTTP API) on its own address, with one I/O thread and short
// timeouts, which is all a scraper needs.
//
// Not prometheus-cpp's Exposer: its civetweb threads are created with a
// 100 KiB stack, smaller than the static TLS LibTorch's dependencies bring
// into this process, so pthread_create fails with EINVAL.
//
// Who may call it: the server. Thread-safe.
#ifndef MUGL_SERVER_HTTP_METRICS_ENDPOINT_H_
#define MUGL_SERVER_HTTP_METRICS_ENDPOINT_H_

#include <prometheus/registry.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/http/http_server.h"
#include "server/ops/metrics.h"

namespace mugl::server {

// Listens on `address` (HttpServerOptions::address: "host:port", IPv4 or
// IPv6, bare or in brackets, "[::1]:9464"; an empty host is every IPv4
// address; port 0 picks a free one). `metrics` (may be null) counts the
// endpoint's own connections as listener "metrics".
absl::StatusOr<std::unique_ptr<HttpServer>> StartMetricsEndpoint(
    const std::string& address, std::shared_ptr<prometheus::Registry> registry,
    ServerMetrics* metrics);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_METRICS_ENDPOINT_H_
