#include "server/http/metrics_endpoint.h"

#include <prometheus/text_serializer.h>

#include <utility>
#include <vector>

namespace mugl::server {

absl::StatusOr<std::unique_ptr<HttpServer>> StartMetricsEndpoint(
    const std::string& address, std::shared_ptr<prometheus::Registry> registry,
    ServerMetrics* metrics) {
  HttpServerOptions options;
  options.name = "metrics";
  options.address = address;
  options.io_threads = 1;
  options.request_timeout = absl::Seconds(2);
  options.idle_timeout = absl::Seconds(2);
  options.write_timeout = absl::Seconds(2);
  options.max_connections = 256;
  options.max_body_bytes = 1024;
  options.metrics = metrics;
  std::vector<HttpRoute> routes;
  routes.push_back(
      {"GET", "/metrics",
       [registry =
            std::move(registry)](std::shared_ptr<HttpExchange> exchange) {
         HttpResponse response;
         response.content_type = "text/plain; version=0.0.4; charset=utf-8";
         response.body =
             prometheus::TextSerializer().Serialize(registry->Collect());
         exchange->Respond(std::move(response));
       }});
  return HttpServer::Start(options, std::move(routes));
}

}  // namespace mugl::server
