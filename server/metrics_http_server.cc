#include "server/metrics_http_server.h"

#include <prometheus/text_serializer.h>

#include <utility>

namespace mugl::server {

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& address,
    std::shared_ptr<prometheus::Registry> registry) {
  HttpListenerOptions options;
  options.name = "metrics";
  options.address = address;
  options.threads = 2;
  options.read_timeout = absl::Seconds(2);
  options.write_timeout = absl::Seconds(2);
  options.keep_alive_timeout = absl::Seconds(2);
  options.max_body_bytes = 1024;
  absl::StatusOr<std::unique_ptr<HttpListener>> listener = HttpListener::Start(
      options, [registry = std::move(registry)](httplib::Server& server) {
        server.Get("/metrics", [registry](const httplib::Request&,
                                          httplib::Response& res) {
          res.set_content(
              prometheus::TextSerializer().Serialize(registry->Collect()),
              "text/plain; version=0.0.4; charset=utf-8");
        });
      });
  if (!listener.ok()) return listener.status();
  return std::unique_ptr<MetricsHttpServer>(
      new MetricsHttpServer(*std::move(listener)));
}

}  // namespace mugl::server
