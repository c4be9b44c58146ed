// The Prometheus scrape endpoint: GET /metrics answers the registry in the
// text exposition format (prometheus::TextSerializer); any other path is
// 404. Served by an HttpListener (cpp-httplib) on its own address with two
// threads and short timeouts, which is all a scraper needs.
//
// Not prometheus-cpp's Exposer: its civetweb threads are created with a
// 100 KiB stack, smaller than the static TLS LibTorch's dependencies bring
// into this process, so pthread_create fails with EINVAL.
//
// Who may call it: the server (Start, destructor). Thread-safe.
#ifndef MUGL_SERVER_METRICS_HTTP_SERVER_H_
#define MUGL_SERVER_METRICS_HTTP_SERVER_H_

#include <prometheus/registry.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/http_listener.h"

namespace mugl::server {

class MetricsHttpServer {
 public:
  // Listens on `address` (HttpListenerOptions::address: "host:port", IPv4
  // or IPv6, bare or in brackets, "[::1]:9464"; an empty host is every IPv4
  // address; port 0 picks a free one).
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry);
  // Stops serving and joins the threads.
  ~MetricsHttpServer() = default;
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  int port() const { return listener_->port(); }

 private:
  explicit MetricsHttpServer(std::unique_ptr<HttpListener> listener)
      : listener_(std::move(listener)) {}

  const std::unique_ptr<HttpListener> listener_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_METRICS_HTTP_SERVER_H_
