// What every call of either edge needs, owned by the server and outliving the
// calls: the registry its model comes from, the batcher, admission (and the
// drain), the metrics and the per-request limits. Both edges (grpc/, http/)
// pass it to the core's calls (generate_call.h, unary_calls.h).
//
// Who may call it: the server builds it; the edges and the core read it.
// A plain struct of pointers to thread-safe objects.
#ifndef MUGL_SERVER_CORE_SERVING_DEPENDENCIES_H_
#define MUGL_SERVER_CORE_SERVING_DEPENDENCIES_H_

#include "server/batching/scheduler.h"
#include "server/core/call_admission.h"
#include "server/core/request_validation.h"
#include "server/models/model_registry.h"
#include "server/ops/metrics.h"

namespace mugl::server {

class TaskPool;  // task_pool.h

struct ServingDependencies {
  ModelRegistry* registry = nullptr;
  BatchScheduler* scheduler = nullptr;
  CallAdmission* admission = nullptr;
  ServerMetrics* metrics = nullptr;  // may be null
  // Work too long for a gRPC, I/O or delivery thread (composing timelines).
  TaskPool* background = nullptr;
  RequestLimits limits;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_SERVING_DEPENDENCIES_H_
