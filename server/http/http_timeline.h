// POST /v1/timelines:generate: a GenerateTimelineRequest as JSON (protobuf's
// mapping, as /v1/motions:generate) answered with the composed timeline as
// one JSON document (docs/http.md: {"segments": [...], "totalFrames": N,
// "firstFrame": 0, "motion": {...}}, the one TimelinePart holding every
// frame), or, with `?format=` (json, npz, bvh, html, gltf, glb, smplx; `?up=`
// for smplx), that export format's file(s) of the timeline's motion, named
// "timeline_seed<seed>", several zipped. Through the core's TimelineCall: the
// same validation, admission, deadline (`?timeout=`) and drain as gRPC.
//
// Who may call it: the HTTP API's route. Thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_TIMELINE_H_
#define MUGL_SERVER_HTTP_HTTP_TIMELINE_H_

#include <memory>

#include "server/core/serving_dependencies.h"
#include "server/http/http_export.h"  // BlockingRunner
#include "server/http/http_server.h"

namespace mugl::server {

void HandleTimeline(const ServingDependencies& deps,
                    const BlockingRunner& render_pool,
                    std::shared_ptr<HttpExchange> exchange);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_TIMELINE_H_
