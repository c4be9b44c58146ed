// The HTTP/JSON API beside gRPC (docs/http.md): the HTTP edge of the core's
// calls, as routes of an HttpServer. Each goes the same way as its gRPC
// method behind the edge (the same core calls: admission, validation,
// scheduler, flow control and metrics, labelled protocol="http"):
//
//   POST /v1/motions:generate   GenerateRequest JSON -> streamed motions
//                               (http_generate_stream.h), ?timeout= or a
//                               Request-Timeout header for the deadline
//   POST /v1/motions:export     the files mugl-client writes for them
//                               (http_export.h)
//   GET  /v1/actions            ListActionsResponse JSON
//   GET  /v1/model              ModelInfo JSON
//   GET  /v1/models             ListModelsResponse JSON
//   GET  /healthz               200 while the process serves HTTP
//   GET  /readyz                200 once a model is loaded and until draining
//                               begins, else 503
//   GET  /                      the playground page (playground_page.h)
//
// Errors before the first motion: the HTTP status for the gRPC code
// (http_status.h) and the JSON error object; after it, the framing's error
// frame.
//
// Who may call it: the server, which keeps it alive until the HttpServer
// serving its routes has stopped. Thread-safe: the handlers run on the
// server's I/O threads and share only thread-safe dependencies.
#ifndef MUGL_SERVER_HTTP_HTTP_API_H_
#define MUGL_SERVER_HTTP_HTTP_API_H_

#include <boost/asio/thread_pool.hpp>
#include <vector>

#include "server/core/serving_dependencies.h"
#include "server/core/unary_calls.h"
#include "server/http/http_server.h"

namespace mugl::server {

class HttpApi {
 public:
  // `render_threads`: threads that render exports (off the I/O threads).
  explicit HttpApi(const ServingDependencies& deps, int render_threads = 2);
  ~HttpApi();  // waits for exports being rendered
  HttpApi(const HttpApi&) = delete;
  HttpApi& operator=(const HttpApi&) = delete;

  std::vector<HttpRoute> Routes();

 private:
  const ServingDependencies deps_;
  const UnaryCalls unary_;
  boost::asio::thread_pool render_pool_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_API_H_
