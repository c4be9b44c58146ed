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

#include <cstdint>
#include <functional>
#include <memory>

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "server/core/serving_dependencies.h"
#include "server/http/http_message.h"
#include "server/http/http_server.h"

namespace mugl::server {

// Runs a task on a thread where blocking work is fine.
using BlockingRunner = std::function<void(std::function<void()>)>;

// The export format a query asks for (?format=, required), the motion
// (?index=, -1: all) and SMPL-X's up axis (?up=z|y, for format=smplx only).
struct ExportQuery {
  ExportFormat format = ExportFormat::kJson;
  int64_t index = -1;
  SmplxUpAxis smplx_up = SmplxUpAxis::kZ;
};

// InvalidArgument naming the parameter ("format: ...", "index: ...", "up:
// ...").
absl::StatusOr<ExportQuery> ReadExportQuery(const HttpRequest& req);

// 200 with `file` as an attachment (Content-Disposition with its name, its
// media type, no caching).
HttpResponse DownloadResponse(ExportFile file);

void HandleExport(const ServingDependencies& deps,
                  const BlockingRunner& render_pool,
                  std::shared_ptr<HttpExchange> exchange);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_EXPORT_H_
