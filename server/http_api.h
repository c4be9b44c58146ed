// The HTTP/JSON API beside gRPC (docs/http.md): the routes it installs on an
// HttpListener, each going the same way as its gRPC method behind the edge
// (the same admission, validation, scheduler, flow control and metrics,
// labelled protocol="http"):
//
//   POST /v1/motions:generate   GenerateRequest JSON -> streamed motions
//                               (http_motion_framing.h), ?timeout= or a
//                               Request-Timeout header for the deadline
//   POST /v1/motions:export     the files mugl-client writes for them
//                               (http_export.h)
//   GET  /v1/actions            ListActionsResponse JSON
//   GET  /v1/model              ModelInfo JSON
//   GET  /healthz               200 while the process serves HTTP
//   GET  /readyz                200 once a model is loaded and until draining
//                               begins, else 503
//   GET  /                      the playground page (playground_page.h)
//
// Errors before the first motion: the HTTP status for the gRPC code
// (http_status.h) and the JSON error object; after it, the framing's error
// frame.
//
// Who may call it: the server, once, before the listener starts. Thread-safe:
// the handlers run on the listener's threads and share only thread-safe
// dependencies.
#ifndef MUGL_SERVER_HTTP_API_H_
#define MUGL_SERVER_HTTP_API_H_

#include <httplib.h>

#include "server/generate_reactor.h"
#include "server/health_state.h"

namespace mugl::server {

struct HttpApiDependencies {
  GenerateDependencies generate;  // as for the gRPC service
  HealthState* health = nullptr;  // not null
};

// Installs the routes on `server`; `deps` must outlive it.
void InstallHttpApi(const HttpApiDependencies& deps, httplib::Server& server);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_API_H_
