// A minimal HTTP/1.x server for Prometheus scrapes: GET /metrics answers the
// registry in the text exposition format (prometheus::TextSerializer), any
// other path 404. One thread serves connections one at a time, each with
// short socket timeouts, which is all a scraper needs.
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
#include <thread>

#include "absl/status/statusor.h"

namespace mugl::server {

class MetricsHttpServer {
 public:
  // Listens on `address` ("host:port": an IPv4 or IPv6 address, the latter
  // bare or in brackets, "[::1]:9464"; an empty host is every IPv4 address;
  // port 0 picks a free one).
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry);
  // Stops serving and joins the thread.
  ~MetricsHttpServer();
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  int port() const { return port_; }

 private:
  MetricsHttpServer(int listen_fd, int wake_read_fd, int wake_write_fd,
                    int port, std::shared_ptr<prometheus::Registry> registry);
  void Serve();
  void HandleConnection(int fd);

  const int listen_fd_;
  const int wake_read_fd_;  // becomes readable when the server stops
  const int wake_write_fd_;
  const int port_;
  const std::shared_ptr<prometheus::Registry> registry_;
  std::thread thread_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_METRICS_HTTP_SERVER_H_
