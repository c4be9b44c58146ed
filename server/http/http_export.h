// POST /v1/motions:export?format=json|npz|bvh|html|gltf|glb[&index=I]: the
// files mugl-client writes for a GenerateRequest's motions, produced by the
// same exporters (motion/export/) from the motions the same call core
// generates (core/generate_call.h: the same admission, validation and
// scheduler as /v1/motions:generate; the call recorded as method Export).
// With `index`, motion I of the request alone (motions 0..I are generated:
// motion I of a request does not depend on the count); without, all of them.
// One file is sent as itself, several (all motions, or a two-person BVH) as
// one zip, each with Content-Disposition: attachment and its file name.
// The files are rendered on `render_pool`, never on an I/O or the
// scheduler's thread.
//
// Who may call it: the HTTP API's routes. Thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_EXPORT_H_
#define MUGL_SERVER_HTTP_HTTP_EXPORT_H_

#include <functional>
#include <memory>

#include "server/core/serving_dependencies.h"
#include "server/http/http_server.h"

namespace mugl::server {

// Runs a task on a thread where blocking work is fine.
using BlockingRunner = std::function<void(std::function<void()>)>;

void HandleExport(const ServingDependencies& deps,
                  const BlockingRunner& render_pool,
                  std::shared_ptr<HttpExchange> exchange);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_EXPORT_H_
