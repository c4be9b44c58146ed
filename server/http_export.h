// POST /v1/motions:export?format=json|npz|bvh|html|gltf|glb[&index=I]: the
// files mugl-client writes for a GenerateRequest's motions, produced by the
// same exporters (motion/export/) from the motions the same path generates
// (same admission, validation and scheduler as /v1/motions:generate). With
// `index`, motion I of the request alone (motions 0..I are generated: motion
// I of a request does not depend on the count); without, all of them. One
// file is sent as itself, several (all motions, or a two-person BVH) as one
// zip, each with Content-Disposition: attachment and its file name.
//
// Who may call it: the HTTP API's routes. Thread-safe.
#ifndef MUGL_SERVER_HTTP_EXPORT_H_
#define MUGL_SERVER_HTTP_EXPORT_H_

#include <httplib.h>

#include "server/http_api.h"

namespace mugl::server {

void HandleExport(const HttpApiDependencies& deps, const httplib::Request& req,
                  httplib::Response& res);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_EXPORT_H_
